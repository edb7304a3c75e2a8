<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-12T19:57:53.701034+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="networks/urban_straight/urban_straight.nod.xml"/>
        <edge-files value="networks/urban_straight/urban_straight.edg.xml"/>
    </input>

    <output>
        <output-file value="networks/urban_straight/urban_straight.net.xml.part"/>
        <output.street-names value="true"/>
    </output>

    <junctions>
        <junctions.internal-link-detail value="20"/>
    </junctions>

    <report>
        <no-warnings value="true"/>
    </report>

</netconvertConfiguration>
-->

<net version="1.20" junctionCornerDetail="5" junctionLinkDetail="20" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.00,0.00" convBoundary="0.00,0.00,400.00,0.00" origBoundary="0.00,0.00,400.00,0.00" projParameter="!"/>

    <edge id=":east_0" function="internal">
        <lane id=":east_0_0" index="0" allow="passenger bicycle" speed="3.67" length="4.73" width="3.20" shape="400.00,-1.60 400.32,-1.43 400.60,-1.26 400.85,-1.09 401.06,-0.93 401.24,-0.76 401.38,-0.59 401.49,-0.42 401.56,-0.25 401.60,-0.08 401.60,0.08 401.56,0.25 401.49,0.42 401.38,0.59 401.24,0.76 401.06,0.93 400.85,1.09 400.60,1.26 400.32,1.43 400.00,1.60"/>
    </edge>
    <edge id=":west_0" function="internal">
        <lane id=":west_0_0" index="0" allow="passenger bicycle" speed="3.67" length="4.73" width="3.20" shape="0.00,1.60 -0.32,1.43 -0.60,1.26 -0.85,1.09 -1.06,0.93 -1.24,0.76 -1.38,0.59 -1.49,0.42 -1.56,0.25 -1.60,0.08 -1.60,-0.08 -1.56,-0.25 -1.49,-0.42 -1.38,-0.59 -1.24,-0.76 -1.06,-0.93 -0.85,-1.09 -0.60,-1.26 -0.32,-1.43 0.00,-1.60"/>
    </edge>

    <edge id="E0" from="west" to="east" name="Main Street eastbound" priority="2">
        <lane id="E0_0" index="0" allow="pedestrian" speed="13.89" length="400.00" width="2.00" shape="0.00,-8.90 400.00,-8.90"/>
        <lane id="E0_1" index="1" allow="bicycle" speed="13.89" length="400.00" width="1.50" shape="0.00,-7.15 400.00,-7.15"/>
        <lane id="E0_2" index="2" allow="passenger bicycle" speed="13.89" length="400.00" width="3.20" shape="0.00,-4.80 400.00,-4.80"/>
        <lane id="E0_3" index="3" allow="passenger bicycle" speed="13.89" length="400.00" width="3.20" shape="0.00,-1.60 400.00,-1.60"/>
    </edge>
    <edge id="W0" from="east" to="west" name="Main Street westbound" priority="2">
        <lane id="W0_0" index="0" allow="pedestrian" speed="13.89" length="400.00" width="2.00" shape="400.00,8.90 0.00,8.90"/>
        <lane id="W0_1" index="1" allow="bicycle" speed="13.89" length="400.00" width="1.50" shape="400.00,7.15 0.00,7.15"/>
        <lane id="W0_2" index="2" allow="passenger bicycle" speed="13.89" length="400.00" width="3.20" shape="400.00,4.80 0.00,4.80"/>
        <lane id="W0_3" index="3" allow="passenger bicycle" speed="13.89" length="400.00" width="3.20" shape="400.00,1.60 0.00,1.60"/>
    </edge>

    <junction id="east" type="priority" x="400.00" y="0.00" incLanes="E0_0 E0_1 E0_2 E0_3" intLanes=":east_0_0" shape="400.00,0.00 400.00,-9.90 400.00,0.00">
        <request index="0" response="0" foes="0" cont="0"/>
    </junction>
    <junction id="west" type="priority" x="0.00" y="0.00" incLanes="W0_0 W0_1 W0_2 W0_3" intLanes=":west_0_0" shape="0.00,0.00 0.00,9.90 0.00,0.00">
        <request index="0" response="0" foes="0" cont="0"/>
    </junction>

    <connection from="E0" to="W0" fromLane="3" toLane="3" via=":east_0_0" dir="t" state="M"/>
    <connection from="W0" to="E0" fromLane="3" toLane="3" via=":west_0_0" dir="t" state="M"/>

    <connection from=":east_0" to="W0" fromLane="0" toLane="3" dir="t" state="M"/>
    <connection from=":west_0" to="E0" fromLane="0" toLane="3" dir="t" state="M"/>

</net>
