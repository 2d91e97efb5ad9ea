"""The ``laundry_station`` model package: where ``package://laundry_station/...`` lives."""

from __future__ import annotations

from pathlib import Path

from pydrake.multibody.parsing import PackageMap, Parser

MODELS_DIR = Path(__file__).resolve().parent.parent / "models"
PACKAGE_NAME = "laundry_station"
INTERNET_PACKAGES = ("drake_models",)  # Drake fetches these from the internet on first use


def add_package(package_map: PackageMap) -> None:
    """Registers ``laundry_station`` (``models/package.xml``) in a Drake package map."""
    if not package_map.Contains(PACKAGE_NAME):
        package_map.AddPackageXml(str(MODELS_DIR / "package.xml"))


def make_parser(plant, scene_graph=None) -> Parser:
    """A Drake ``Parser`` for ``plant`` that knows the ``laundry_station`` package."""
    parser = Parser(plant) if scene_graph is None else Parser(plant, scene_graph)
    add_package(parser.package_map())
    return parser


def resolve_package_url(url: str) -> Path:
    """The file behind a model URL; raises FileNotFoundError naming the URL.

    ``package://laundry_station/...`` resolves into ``models/``; ``package://drake/...``
    into Drake's installed share folder. The packages in ``INTERNET_PACKAGES`` are refused:
    their files download from the internet.
    """
    package_map = PackageMap()
    add_package(package_map)
    if url.startswith("package://"):
        package, _, rest = url[len("package://") :].partition("/")
        if package in INTERNET_PACKAGES:
            raise FileNotFoundError(f"{url}: '{package}' downloads from the internet; not allowed")
        if not package_map.Contains(package):
            raise FileNotFoundError(f"{url}: unknown package '{package}'")
        path = Path(package_map.GetPath(package)) / rest
    elif url.startswith("file://"):
        path = Path(url[len("file://") :])
    else:
        path = Path(url)
    if not path.is_file():
        raise FileNotFoundError(f"{url}: no such file ({path})")
    return path
