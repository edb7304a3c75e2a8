<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-12T19:57:53.586515+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="networks/driveway/driveway.nod.xml"/>
        <edge-files value="networks/driveway/driveway.edg.xml"/>
    </input>

    <output>
        <output-file value="networks/driveway/driveway.net.xml.part"/>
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

    <location netOffset="0.00,40.00" convBoundary="0.00,0.00,400.00,40.00" origBoundary="0.00,-40.00,400.00,0.00" projParameter="!"/>

    <edge id=":D_0" function="internal">
        <lane id=":D_0_0" index="0" allow="passenger bicycle" speed="3.55" length="4.43" width="3.00" shape="148.50,0.00 148.66,-0.30 148.82,-0.57 148.97,-0.80 149.13,-1.00 149.29,-1.16 149.45,-1.30 149.61,-1.40 149.76,-1.46 149.92,-1.50 150.08,-1.50 150.24,-1.46 150.39,-1.40 150.55,-1.30 150.71,-1.16 150.87,-1.00 151.03,-0.80 151.18,-0.57 151.34,-0.30 151.50,0.00"/>
    </edge>
    <edge id=":E_0" function="internal">
        <lane id=":E_0_0" index="0" allow="passenger bicycle" speed="3.67" length="4.73" width="3.20" shape="400.00,38.40 400.32,38.57 400.60,38.74 400.85,38.91 401.06,39.07 401.24,39.24 401.38,39.41 401.49,39.58 401.56,39.75 401.60,39.92 401.60,40.08 401.56,40.25 401.49,40.42 401.38,40.59 401.24,40.76 401.06,40.93 400.85,41.09 400.60,41.26 400.32,41.43 400.00,41.60"/>
    </edge>
    <edge id=":M_0" function="internal">
        <lane id=":M_0_0" index="0" allow="bicycle" speed="13.89" length="9.00" width="1.50" shape="154.50,43.95 145.50,43.95"/>
        <lane id=":M_0_1" index="1" allow="passenger bicycle" speed="13.89" length="9.00" width="3.20" shape="154.50,41.60 145.50,41.60"/>
    </edge>
    <edge id=":M_2" function="internal">
        <lane id=":M_2_0" index="0" allow="passenger bicycle" speed="7.67" length="2.68" width="3.00" shape="154.50,41.60 153.89,41.57 153.30,41.49 152.75,41.36 152.24,41.17 151.91,41.00"/>
    </edge>
    <edge id=":M_3" function="internal">
        <lane id=":M_3_0" index="0" allow="passenger bicycle" speed="3.67" length="1.39" width="3.20" shape="154.50,41.60 154.18,41.43 153.90,41.26 153.65,41.09 153.44,40.93 153.35,40.84"/>
    </edge>
    <edge id=":M_13" function="internal">
        <lane id=":M_13_0" index="0" allow="passenger bicycle" speed="7.67" length="10.28" width="3.00" shape="151.91,41.00 151.76,40.92 151.31,40.62 150.89,40.27 150.51,39.86 150.16,39.40 149.85,38.89 149.56,38.32 149.31,37.69 149.10,37.01 148.92,36.28 148.77,35.49 148.65,34.65 148.57,33.75 148.52,32.80 148.50,31.80"/>
    </edge>
    <edge id=":M_14" function="internal">
        <lane id=":M_14_0" index="0" allow="passenger bicycle" speed="3.67" length="3.34" width="3.20" shape="153.35,40.84 153.26,40.76 153.12,40.59 153.01,40.42 152.94,40.25 152.90,40.08 152.90,39.92 152.94,39.75 153.01,39.58 153.12,39.41 153.26,39.24 153.44,39.07 153.65,38.91 153.90,38.74 154.18,38.57 154.50,38.40"/>
    </edge>
    <edge id=":M_4" function="internal">
        <lane id=":M_4_0" index="0" allow="bicycle" speed="5.17" length="5.37" width="1.50" shape="152.25,31.80 152.26,32.24 152.27,32.65 152.31,33.04 152.35,33.40 152.41,33.74 152.47,34.06 152.56,34.35 152.65,34.63 152.75,34.87 152.87,35.10 153.00,35.30 153.15,35.47 153.30,35.63 153.47,35.76 153.65,35.86 153.85,35.94 154.05,36.00 154.27,36.04 154.50,36.05"/>
        <lane id=":M_4_1" index="1" allow="passenger bicycle" speed="6.15" length="8.01" width="3.20" shape="151.50,31.80 151.51,32.48 151.53,33.12 151.57,33.72 151.63,34.29 151.71,34.82 151.80,35.31 151.91,35.77 152.03,36.19 152.17,36.57 152.33,36.92 152.51,37.23 152.70,37.50 152.90,37.74 153.13,37.94 153.37,38.11 153.63,38.24 153.90,38.33 154.19,38.38 154.50,38.40"/>
    </edge>
    <edge id=":M_6" function="internal">
        <lane id=":M_6_0" index="0" allow="passenger bicycle" speed="7.66" length="12.97" width="3.20" shape="151.50,31.80 151.48,32.80 151.43,33.75 151.35,34.65 151.23,35.49 151.08,36.28 150.90,37.01 150.69,37.69 150.44,38.32 150.15,38.89 149.84,39.40 149.49,39.86 149.11,40.27 148.69,40.62 148.24,40.92 147.76,41.17 147.25,41.36 146.70,41.49 146.11,41.57 145.50,41.60"/>
    </edge>
    <edge id=":M_7" function="internal">
        <lane id=":M_7_0" index="0" allow="passenger bicycle" speed="3.55" length="4.43" width="3.00" shape="151.50,31.80 151.34,32.10 151.18,32.37 151.03,32.60 150.87,32.80 150.71,32.96 150.55,33.10 150.39,33.20 150.24,33.26 150.08,33.30 149.92,33.30 149.76,33.26 149.61,33.20 149.45,33.10 149.29,32.96 149.13,32.80 148.97,32.60 148.82,32.37 148.66,32.10 148.50,31.80"/>
    </edge>
    <edge id=":M_8" function="internal">
        <lane id=":M_8_0" index="0" allow="bicycle" speed="4.96" length="5.37" width="1.50" shape="145.50,36.05 145.73,36.04 145.95,36.00 146.15,35.94 146.35,35.86 146.53,35.76 146.70,35.63 146.85,35.47 147.00,35.30 147.13,35.10 147.25,34.87 147.35,34.63 147.44,34.35 147.53,34.06 147.59,33.74 147.65,33.40 147.69,33.04 147.73,32.65 147.74,32.24 147.75,31.80"/>
    </edge>
    <edge id=":M_9" function="internal">
        <lane id=":M_9_0" index="0" allow="bicycle" speed="13.89" length="9.00" width="1.50" shape="145.50,36.05 154.50,36.05"/>
    </edge>
    <edge id=":M_10" function="internal">
        <lane id=":M_10_0" index="0" allow="passenger bicycle" speed="6.17" length="3.46" width="3.00" shape="145.50,38.40 145.81,38.38 146.10,38.33 146.37,38.24 146.63,38.11 146.87,37.94 147.10,37.74 147.30,37.50 147.49,37.23 147.67,36.92 147.83,36.57 147.93,36.29"/>
    </edge>
    <edge id=":M_11" function="internal">
        <lane id=":M_11_0" index="0" allow="passenger bicycle" speed="13.89" length="9.00" width="3.20" shape="145.50,38.40 154.50,38.40"/>
    </edge>
    <edge id=":M_12" function="internal">
        <lane id=":M_12_0" index="0" allow="passenger bicycle" speed="3.67" length="1.39" width="3.20" shape="145.50,38.40 145.82,38.57 146.10,38.74 146.35,38.91 146.56,39.07 146.65,39.16"/>
    </edge>
    <edge id=":M_15" function="internal">
        <lane id=":M_15_0" index="0" allow="passenger bicycle" speed="6.17" length="4.55" width="3.00" shape="147.93,36.29 147.97,36.19 148.09,35.77 148.20,35.31 148.29,34.82 148.37,34.29 148.43,33.72 148.47,33.12 148.49,32.48 148.50,31.80"/>
    </edge>
    <edge id=":M_16" function="internal">
        <lane id=":M_16_0" index="0" allow="passenger bicycle" speed="3.67" length="3.34" width="3.20" shape="146.65,39.16 146.74,39.24 146.88,39.41 146.99,39.58 147.06,39.75 147.10,39.92 147.10,40.08 147.06,40.25 146.99,40.42 146.88,40.59 146.74,40.76 146.56,40.93 146.35,41.09 146.10,41.26 145.82,41.43 145.50,41.60"/>
    </edge>
    <edge id=":W_0" function="internal">
        <lane id=":W_0_0" index="0" allow="passenger bicycle" speed="3.67" length="4.73" width="3.20" shape="0.00,41.60 -0.32,41.43 -0.60,41.26 -0.85,41.09 -1.06,40.93 -1.24,40.76 -1.38,40.59 -1.49,40.42 -1.56,40.25 -1.60,40.08 -1.60,39.92 -1.56,39.75 -1.49,39.58 -1.38,39.41 -1.24,39.24 -1.06,39.07 -0.85,38.91 -0.60,38.74 -0.32,38.57 0.00,38.40"/>
    </edge>

    <edge id="D2M" from="D" to="M" name="driveway out" priority="1">
        <lane id="D2M_0" index="0" allow="passenger bicycle" speed="13.89" length="31.80" width="3.00" shape="151.50,0.00 151.50,31.80"/>
    </edge>
    <edge id="E2M" from="E" to="M" name="Elm Road westbound" priority="3">
        <lane id="E2M_0" index="0" allow="pedestrian" speed="13.89" length="245.50" width="2.00" shape="400.00,45.70 154.50,45.70"/>
        <lane id="E2M_1" index="1" allow="bicycle" speed="13.89" length="245.50" width="1.50" shape="400.00,43.95 154.50,43.95"/>
        <lane id="E2M_2" index="2" allow="passenger bicycle" speed="13.89" length="245.50" width="3.20" shape="400.00,41.60 154.50,41.60"/>
    </edge>
    <edge id="M2D" from="M" to="D" name="driveway in" priority="1">
        <lane id="M2D_0" index="0" allow="passenger bicycle" speed="13.89" length="31.80" width="3.00" shape="148.50,31.80 148.50,0.00"/>
    </edge>
    <edge id="M2E" from="M" to="E" name="Elm Road eastbound" priority="3">
        <lane id="M2E_0" index="0" allow="pedestrian" speed="13.89" length="245.50" width="2.00" shape="154.50,34.30 400.00,34.30"/>
        <lane id="M2E_1" index="1" allow="bicycle" speed="13.89" length="245.50" width="1.50" shape="154.50,36.05 400.00,36.05"/>
        <lane id="M2E_2" index="2" allow="passenger bicycle" speed="13.89" length="245.50" width="3.20" shape="154.50,38.40 400.00,38.40"/>
    </edge>
    <edge id="M2W" from="M" to="W" name="Elm Road westbound" priority="3">
        <lane id="M2W_0" index="0" allow="pedestrian" speed="13.89" length="145.50" width="2.00" shape="145.50,45.70 0.00,45.70"/>
        <lane id="M2W_1" index="1" allow="bicycle" speed="13.89" length="145.50" width="1.50" shape="145.50,43.95 0.00,43.95"/>
        <lane id="M2W_2" index="2" allow="passenger bicycle" speed="13.89" length="145.50" width="3.20" shape="145.50,41.60 0.00,41.60"/>
    </edge>
    <edge id="W2M" from="W" to="M" name="Elm Road eastbound" priority="3">
        <lane id="W2M_0" index="0" allow="pedestrian" speed="13.89" length="145.50" width="2.00" shape="0.00,34.30 145.50,34.30"/>
        <lane id="W2M_1" index="1" allow="bicycle" speed="13.89" length="145.50" width="1.50" shape="0.00,36.05 145.50,36.05"/>
        <lane id="W2M_2" index="2" allow="passenger bicycle" speed="13.89" length="145.50" width="3.20" shape="0.00,38.40 145.50,38.40"/>
    </edge>

    <junction id="D" type="priority" x="150.00" y="0.00" incLanes="M2D_0" intLanes=":D_0_0" shape="150.00,0.00 147.00,0.00 150.00,0.00">
        <request index="0" response="0" foes="0" cont="0"/>
    </junction>
    <junction id="E" type="priority" x="400.00" y="40.00" incLanes="M2E_0 M2E_1 M2E_2" intLanes=":E_0_0" shape="400.00,40.00 400.00,33.30 400.00,40.00">
        <request index="0" response="0" foes="0" cont="0"/>
    </junction>
    <junction id="M" type="priority" x="150.00" y="40.00" incLanes="E2M_0 E2M_1 E2M_2 D2M_0 W2M_0 W2M_1 W2M_2" intLanes=":M_0_0 :M_0_1 :M_13_0 :M_14_0 :M_4_0 :M_4_1 :M_6_0 :M_7_0 :M_8_0 :M_9_0 :M_15_0 :M_11_0 :M_16_0" shape="154.50,46.70 154.50,33.30 153.67,33.13 153.38,32.92 153.17,32.63 153.04,32.26 153.00,31.80 147.00,31.80 146.83,32.63 146.62,32.93 146.33,33.13 145.96,33.26 145.50,33.30 145.50,46.70">
        <request index="0"  response="0000000000000" foes="0000000000000" cont="0"/>
        <request index="1"  response="0000000000000" foes="1000001000000" cont="0"/>
        <request index="2"  response="0111100000000" foes="0111111000000" cont="1"/>
        <request index="3"  response="0100000100000" foes="0100000100000" cont="1"/>
        <request index="4"  response="0001000000000" foes="0001000000000" cont="0"/>
        <request index="5"  response="0101000000000" foes="0101000001000" cont="0"/>
        <request index="6"  response="0101000000110" foes="1101000000110" cont="0"/>
        <request index="7"  response="0010100000100" foes="0010100000100" cont="0"/>
        <request index="8"  response="0000000000000" foes="0010010000100" cont="0"/>
        <request index="9"  response="0000000000000" foes="0010001110100" cont="0"/>
        <request index="10" response="0001100000000" foes="0001110000100" cont="1"/>
        <request index="11" response="0000000000000" foes="0000001101100" cont="0"/>
        <request index="12" response="0000001000010" foes="0000001000010" cont="1"/>
    </junction>
    <junction id="W" type="priority" x="0.00" y="40.00" incLanes="M2W_0 M2W_1 M2W_2" intLanes=":W_0_0" shape="0.00,40.00 0.00,46.70 0.00,40.00">
        <request index="0" response="0" foes="0" cont="0"/>
    </junction>

    <junction id=":M_13_0" type="internal" x="151.91" y="41.00" incLanes=":M_2_0 W2M_1 W2M_2" intLanes=":M_6_0 :M_7_0 :M_8_0 :M_9_0 :M_10_0 :M_11_0"/>
    <junction id=":M_14_0" type="internal" x="153.35" y="40.84" incLanes=":M_3_0 D2M_0 W2M_1 W2M_2" intLanes=":M_4_0 :M_4_1 :M_9_0 :M_11_0"/>
    <junction id=":M_15_0" type="internal" x="147.93" y="36.29" incLanes=":M_10_0 W2M_1" intLanes=":M_2_0 :M_7_0 :M_8_0 :M_9_0"/>
    <junction id=":M_16_0" type="internal" x="146.65" y="39.16" incLanes=":M_12_0 D2M_0 E2M_1 E2M_2" intLanes=":M_0_0 :M_0_1 :M_6_0"/>

    <connection from="D2M" to="M2E" fromLane="0" toLane="1" via=":M_4_0" dir="r" state="m"/>
    <connection from="D2M" to="M2E" fromLane="0" toLane="2" via=":M_4_1" dir="r" state="m"/>
    <connection from="D2M" to="M2W" fromLane="0" toLane="2" via=":M_6_0" dir="l" state="m"/>
    <connection from="D2M" to="M2D" fromLane="0" toLane="0" via=":M_7_0" dir="t" state="m"/>
    <connection from="E2M" to="M2W" fromLane="1" toLane="1" via=":M_0_0" dir="s" state="M"/>
    <connection from="E2M" to="M2W" fromLane="2" toLane="2" via=":M_0_1" dir="s" state="M"/>
    <connection from="E2M" to="M2D" fromLane="2" toLane="0" via=":M_2_0" dir="l" state="m"/>
    <connection from="E2M" to="M2E" fromLane="2" toLane="2" via=":M_3_0" dir="t" state="m"/>
    <connection from="M2D" to="D2M" fromLane="0" toLane="0" via=":D_0_0" dir="t" state="M"/>
    <connection from="M2E" to="E2M" fromLane="2" toLane="2" via=":E_0_0" dir="t" state="M"/>
    <connection from="M2W" to="W2M" fromLane="2" toLane="2" via=":W_0_0" dir="t" state="M"/>
    <connection from="W2M" to="M2D" fromLane="1" toLane="0" via=":M_8_0" dir="r" state="M"/>
    <connection from="W2M" to="M2E" fromLane="1" toLane="1" via=":M_9_0" dir="s" state="M"/>
    <connection from="W2M" to="M2D" fromLane="2" toLane="0" via=":M_10_0" dir="r" state="m"/>
    <connection from="W2M" to="M2E" fromLane="2" toLane="2" via=":M_11_0" dir="s" state="M"/>
    <connection from="W2M" to="M2W" fromLane="2" toLane="2" via=":M_12_0" dir="t" state="m"/>

    <connection from=":D_0" to="D2M" fromLane="0" toLane="0" dir="t" state="M"/>
    <connection from=":E_0" to="E2M" fromLane="0" toLane="2" dir="t" state="M"/>
    <connection from=":M_0" to="M2W" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":M_0" to="M2W" fromLane="1" toLane="2" dir="s" state="M"/>
    <connection from=":M_2" to="M2D" fromLane="0" toLane="0" via=":M_13_0" dir="l" state="m"/>
    <connection from=":M_13" to="M2D" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":M_3" to="M2E" fromLane="0" toLane="2" via=":M_14_0" dir="t" state="m"/>
    <connection from=":M_14" to="M2E" fromLane="0" toLane="2" dir="t" state="M"/>
    <connection from=":M_4" to="M2E" fromLane="0" toLane="1" dir="r" state="M"/>
    <connection from=":M_4" to="M2E" fromLane="1" toLane="2" dir="r" state="M"/>
    <connection from=":M_6" to="M2W" fromLane="0" toLane="2" dir="l" state="M"/>
    <connection from=":M_7" to="M2D" fromLane="0" toLane="0" dir="t" state="M"/>
    <connection from=":M_8" to="M2D" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":M_9" to="M2E" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":M_10" to="M2D" fromLane="0" toLane="0" via=":M_15_0" dir="r" state="m"/>
    <connection from=":M_15" to="M2D" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":M_11" to="M2E" fromLane="0" toLane="2" dir="s" state="M"/>
    <connection from=":M_12" to="M2W" fromLane="0" toLane="2" via=":M_16_0" dir="t" state="m"/>
    <connection from=":M_16" to="M2W" fromLane="0" toLane="2" dir="t" state="M"/>
    <connection from=":W_0" to="W2M" fromLane="0" toLane="2" dir="t" state="M"/>

</net>
