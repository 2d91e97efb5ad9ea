<?xml version="1.0"?>
<package format="2">
  <name>laundry_station</name>
  <version>0.1.0</version>
  <description>
    Robot, tool and scene models (SDFormat, Drake dialect) for the Laundry Station
    simulations: a Doosan-A0509-like cobot, grippers, an iron on an F/T sensor, a washer
    and furniture. URLs: package://laundry_station/&lt;path under models/&gt;.
  </description>
  <maintainer email="laundry-station@example.com">Laundry Station developers</maintainer>
  <license>BSD-3-Clause</license>
  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
