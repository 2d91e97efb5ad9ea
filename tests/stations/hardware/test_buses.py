"""The URLs the hardware interface opens."""

from pydrake.lcm import DrakeLcmParams

from stations.hardware.buses import RECV_BUF_SIZE, hardware_lcm_url


def test_udp_multicast_urls_get_a_large_receive_buffer_unless_they_set_one():
    default = hardware_lcm_url(DrakeLcmParams(lcm_url="memq://null"))
    assert default == f"udpm://239.255.76.67:7667?ttl=0&recv_buf_size={RECV_BUF_SIZE}"
    assert hardware_lcm_url(DrakeLcmParams(lcm_url="udpm://239.255.76.67:7700")) == \
        f"udpm://239.255.76.67:7700?recv_buf_size={RECV_BUF_SIZE}"
    mine = "udpm://239.255.76.67:7700?ttl=0&recv_buf_size=1000000"
    assert hardware_lcm_url(DrakeLcmParams(lcm_url=mine)) == mine
    assert hardware_lcm_url(DrakeLcmParams(lcm_url="memq://test")) == "memq://test"
