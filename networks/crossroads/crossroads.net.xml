<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-15T01:40:21.040493+00:00 by Eclipse SUMO netconvert 1.28.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="networks/crossroads/crossroads.nod.xml"/>
        <edge-files value="networks/crossroads/crossroads.edg.xml"/>
    </input>

    <output>
        <output-file value="networks/crossroads/crossroads.net.xml.part"/>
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

    <location netOffset="150.00,150.00" convBoundary="0.00,0.00,300.00,300.00" origBoundary="-150.00,-150.00,150.00,150.00" projParameter="!"/>

    <edge id=":C_0" function="internal">
        <lane id=":C_0_0" index="0" allow="bicycle" speed="5.57" length="6.90" width="1.50" shape="146.05,158.20 146.04,157.76 146.00,157.35 145.94,156.96 145.86,156.60 145.76,156.26 145.63,155.94 145.47,155.65 145.30,155.37 145.10,155.13 144.87,154.90 144.63,154.70 144.35,154.53 144.06,154.37 143.74,154.24 143.40,154.14 143.04,154.06 142.65,154.00 142.24,153.96 141.80,153.95"/>
    </edge>
    <edge id=":C_1" function="internal">
        <lane id=":C_1_0" index="0" allow="bicycle" speed="13.89" length="16.40" width="1.50" shape="146.05,158.20 146.05,141.80"/>
    </edge>
    <edge id=":C_2" function="internal">
        <lane id=":C_2_0" index="0" allow="bicycle" speed="8.97" length="18.67" width="1.50" shape="146.05,158.20 146.10,157.29 146.26,156.38 146.50,155.46 146.84,154.56 147.25,153.66 147.75,152.79 148.31,151.94 148.93,151.13 149.62,150.35 150.35,149.62 151.13,148.93 151.94,148.31 152.79,147.75 153.66,147.25 154.56,146.84 155.46,146.50 156.38,146.26 157.29,146.10 158.20,146.05"/>
    </edge>
    <edge id=":C_3" function="internal">
        <lane id=":C_3_0" index="0" allow="passenger" speed="7.03" length="10.71" width="3.20" shape="148.40,158.20 148.38,157.52 148.33,156.88 148.24,156.28 148.11,155.71 147.94,155.18 147.74,154.69 147.50,154.23 147.23,153.81 146.92,153.43 146.57,153.08 146.19,152.77 145.77,152.50 145.31,152.26 144.82,152.06 144.29,151.89 143.72,151.76 143.12,151.67 142.48,151.62 141.80,151.60"/>
    </edge>
    <edge id=":C_4" function="internal">
        <lane id=":C_4_0" index="0" allow="passenger" speed="13.89" length="16.40" width="3.20" shape="148.40,158.20 148.40,141.80"/>
    </edge>
    <edge id=":C_5" function="internal">
        <lane id=":C_5_0" index="0" allow="passenger" speed="8.23" length="15.06" width="3.20" shape="148.40,158.20 148.44,157.47 148.57,156.73 148.76,155.99 149.04,155.26 149.37,154.54 149.77,153.84 150.22,153.15 150.73,152.49 151.28,151.87 151.87,151.28 152.49,150.73 153.15,150.22 153.84,149.77 154.54,149.37 155.26,149.04 155.99,148.76 156.73,148.57 157.47,148.44 158.20,148.40"/>
    </edge>
    <edge id=":C_6" function="internal">
        <lane id=":C_6_0" index="0" allow="passenger" speed="3.67" length="4.73" width="3.20" shape="148.40,158.20 148.57,157.88 148.74,157.60 148.91,157.35 149.07,157.14 149.24,156.96 149.41,156.82 149.58,156.71 149.75,156.64 149.92,156.60 150.08,156.60 150.25,156.64 150.42,156.71 150.59,156.82 150.76,156.96 150.93,157.14 151.09,157.35 151.26,157.60 151.43,157.88 151.60,158.20"/>
    </edge>
    <edge id=":C_7" function="internal">
        <lane id=":C_7_0" index="0" allow="bicycle" speed="5.57" length="6.90" width="1.50" shape="158.20,153.95 157.76,153.96 157.35,154.00 156.96,154.06 156.60,154.14 156.26,154.24 155.94,154.37 155.65,154.53 155.37,154.70 155.13,154.90 154.90,155.13 154.70,155.37 154.53,155.65 154.37,155.94 154.24,156.26 154.14,156.60 154.06,156.96 154.00,157.35 153.96,157.76 153.95,158.20"/>
    </edge>
    <edge id=":C_8" function="internal">
        <lane id=":C_8_0" index="0" allow="bicycle" speed="13.89" length="16.40" width="1.50" shape="158.20,153.95 141.80,153.95"/>
    </edge>
    <edge id=":C_9" function="internal">
        <lane id=":C_9_0" index="0" allow="bicycle" speed="8.97" length="9.36" width="1.50" shape="158.20,153.95 157.29,153.90 156.38,153.74 155.46,153.50 154.56,153.16 153.66,152.75 152.79,152.25 151.94,151.69 151.13,151.07 150.35,150.38 149.97,150.00"/>
    </edge>
    <edge id=":C_10" function="internal">
        <lane id=":C_10_0" index="0" allow="passenger" speed="7.03" length="5.80" width="3.20" shape="158.20,151.60 157.52,151.62 156.88,151.67 156.28,151.76 155.71,151.89 155.18,152.06 154.69,152.26 154.23,152.50 153.81,152.77 153.43,153.08 153.08,153.43 152.96,153.58"/>
    </edge>
    <edge id=":C_11" function="internal">
        <lane id=":C_11_0" index="0" allow="passenger" speed="13.89" length="16.40" width="3.20" shape="158.20,151.60 141.80,151.60"/>
    </edge>
    <edge id=":C_12" function="internal">
        <lane id=":C_12_0" index="0" allow="passenger" speed="8.23" length="4.46" width="3.20" shape="158.20,151.60 157.47,151.56 156.73,151.43 155.99,151.24 155.26,150.96 154.54,150.63 153.98,150.31"/>
    </edge>
    <edge id=":C_13" function="internal">
        <lane id=":C_13_0" index="0" allow="passenger" speed="3.67" length="1.39" width="3.20" shape="158.20,151.60 157.88,151.43 157.60,151.26 157.35,151.09 157.14,150.93 157.05,150.84"/>
    </edge>
    <edge id=":C_28" function="internal">
        <lane id=":C_28_0" index="0" allow="bicycle" speed="8.97" length="9.31" width="1.50" shape="149.97,150.00 149.62,149.65 148.93,148.87 148.31,148.06 147.75,147.21 147.25,146.34 146.84,145.44 146.50,144.54 146.26,143.62 146.10,142.71 146.05,141.80"/>
    </edge>
    <edge id=":C_29" function="internal">
        <lane id=":C_29_0" index="0" allow="passenger" speed="7.03" length="4.91" width="3.20" shape="152.96,153.58 152.77,153.81 152.50,154.23 152.26,154.69 152.06,155.18 151.89,155.71 151.76,156.28 151.67,156.88 151.62,157.52 151.60,158.20"/>
    </edge>
    <edge id=":C_30" function="internal">
        <lane id=":C_30_0" index="0" allow="passenger" speed="8.23" length="10.60" width="3.20" shape="153.98,150.31 153.84,150.23 153.15,149.78 152.49,149.27 151.87,148.72 151.28,148.13 150.73,147.51 150.22,146.85 149.77,146.16 149.37,145.46 149.04,144.74 148.76,144.01 148.57,143.27 148.44,142.53 148.40,141.80"/>
    </edge>
    <edge id=":C_31" function="internal">
        <lane id=":C_31_0" index="0" allow="passenger" speed="3.67" length="3.34" width="3.20" shape="157.05,150.84 156.96,150.76 156.82,150.59 156.71,150.42 156.64,150.25 156.60,150.08 156.60,149.92 156.64,149.75 156.71,149.58 156.82,149.41 156.96,149.24 157.14,149.07 157.35,148.91 157.60,148.74 157.88,148.57 158.20,148.40"/>
    </edge>
    <edge id=":C_14" function="internal">
        <lane id=":C_14_0" index="0" allow="bicycle" speed="5.57" length="6.90" width="1.50" shape="153.95,141.80 153.96,142.24 154.00,142.65 154.06,143.04 154.14,143.40 154.24,143.74 154.37,144.06 154.53,144.35 154.70,144.63 154.90,144.87 155.13,145.10 155.37,145.30 155.65,145.47 155.94,145.63 156.26,145.76 156.60,145.86 156.96,145.94 157.35,146.00 157.76,146.04 158.20,146.05"/>
    </edge>
    <edge id=":C_15" function="internal">
        <lane id=":C_15_0" index="0" allow="bicycle" speed="13.89" length="16.40" width="1.50" shape="153.95,141.80 153.95,158.20"/>
    </edge>
    <edge id=":C_16" function="internal">
        <lane id=":C_16_0" index="0" allow="bicycle" speed="8.97" length="18.67" width="1.50" shape="153.95,141.80 153.90,142.71 153.74,143.62 153.50,144.54 153.16,145.44 152.75,146.34 152.25,147.21 151.69,148.06 151.07,148.87 150.38,149.65 149.65,150.38 148.87,151.07 148.06,151.69 147.21,152.25 146.34,152.75 145.44,153.16 144.54,153.50 143.62,153.74 142.71,153.90 141.80,153.95"/>
    </edge>
    <edge id=":C_17" function="internal">
        <lane id=":C_17_0" index="0" allow="passenger" speed="7.03" length="10.71" width="3.20" shape="151.60,141.80 151.62,142.48 151.67,143.12 151.76,143.72 151.89,144.29 152.06,144.82 152.26,145.31 152.50,145.77 152.77,146.19 153.08,146.57 153.43,146.92 153.81,147.23 154.23,147.50 154.69,147.74 155.18,147.94 155.71,148.11 156.28,148.24 156.88,148.33 157.52,148.38 158.20,148.40"/>
    </edge>
    <edge id=":C_18" function="internal">
        <lane id=":C_18_0" index="0" allow="passenger" speed="13.89" length="16.40" width="3.20" shape="151.60,141.80 151.60,158.20"/>
    </edge>
    <edge id=":C_19" function="internal">
        <lane id=":C_19_0" index="0" allow="passenger" speed="8.23" length="15.06" width="3.20" shape="151.60,141.80 151.56,142.53 151.43,143.27 151.24,144.01 150.96,144.74 150.63,145.46 150.23,146.16 149.78,146.85 149.27,147.51 148.72,148.13 148.13,148.72 147.51,149.27 146.85,149.78 146.16,150.23 145.46,150.63 144.74,150.96 144.01,151.24 143.27,151.43 142.53,151.56 141.80,151.60"/>
    </edge>
    <edge id=":C_20" function="internal">
        <lane id=":C_20_0" index="0" allow="passenger" speed="3.67" length="4.73" width="3.20" shape="151.60,141.80 151.43,142.12 151.26,142.40 151.09,142.65 150.93,142.86 150.76,143.04 150.59,143.18 150.42,143.29 150.25,143.36 150.08,143.40 149.92,143.40 149.75,143.36 149.58,143.29 149.41,143.18 149.24,143.04 149.07,142.86 148.91,142.65 148.74,142.40 148.57,142.12 148.40,141.80"/>
    </edge>
    <edge id=":C_21" function="internal">
        <lane id=":C_21_0" index="0" allow="bicycle" speed="5.57" length="6.90" width="1.50" shape="141.80,146.05 142.24,146.04 142.65,146.00 143.04,145.94 143.40,145.86 143.74,145.76 144.06,145.63 144.35,145.47 144.63,145.30 144.87,145.10 145.10,144.87 145.30,144.63 145.47,144.35 145.63,144.06 145.76,143.74 145.86,143.40 145.94,143.04 146.00,142.65 146.04,142.24 146.05,141.80"/>
    </edge>
    <edge id=":C_22" function="internal">
        <lane id=":C_22_0" index="0" allow="bicycle" speed="13.89" length="16.40" width="1.50" shape="141.80,146.05 158.20,146.05"/>
    </edge>
    <edge id=":C_23" function="internal">
        <lane id=":C_23_0" index="0" allow="bicycle" speed="8.97" length="9.36" width="1.50" shape="141.80,146.05 142.71,146.10 143.62,146.26 144.54,146.50 145.44,146.84 146.34,147.25 147.21,147.75 148.06,148.31 148.87,148.93 149.65,149.62 150.03,150.00"/>
    </edge>
    <edge id=":C_24" function="internal">
        <lane id=":C_24_0" index="0" allow="passenger" speed="7.03" length="5.80" width="3.20" shape="141.80,148.40 142.48,148.38 143.12,148.33 143.72,148.24 144.29,148.11 144.82,147.94 145.31,147.74 145.77,147.50 146.19,147.23 146.57,146.92 146.92,146.57 147.04,146.42"/>
    </edge>
    <edge id=":C_25" function="internal">
        <lane id=":C_25_0" index="0" allow="passenger bicycle" speed="13.89" length="16.40" width="3.20" shape="141.80,148.40 158.20,148.40"/>
    </edge>
    <edge id=":C_26" function="internal">
        <lane id=":C_26_0" index="0" allow="passenger" speed="8.23" length="4.46" width="3.20" shape="141.80,148.40 142.53,148.44 143.27,148.57 144.01,148.76 144.74,149.04 145.46,149.37 146.02,149.69"/>
    </edge>
    <edge id=":C_27" function="internal">
        <lane id=":C_27_0" index="0" allow="passenger" speed="3.67" length="1.39" width="3.20" shape="141.80,148.40 142.12,148.57 142.40,148.74 142.65,148.91 142.86,149.07 142.95,149.16"/>
    </edge>
    <edge id=":C_32" function="internal">
        <lane id=":C_32_0" index="0" allow="bicycle" speed="8.97" length="9.31" width="1.50" shape="150.03,150.00 150.38,150.35 151.07,151.13 151.69,151.94 152.25,152.79 152.75,153.66 153.16,154.56 153.50,155.46 153.74,156.38 153.90,157.29 153.95,158.20"/>
    </edge>
    <edge id=":C_33" function="internal">
        <lane id=":C_33_0" index="0" allow="passenger" speed="7.03" length="4.91" width="3.20" shape="147.04,146.42 147.23,146.19 147.50,145.77 147.74,145.31 147.94,144.82 148.11,144.29 148.24,143.72 148.33,143.12 148.38,142.48 148.40,141.80"/>
    </edge>
    <edge id=":C_34" function="internal">
        <lane id=":C_34_0" index="0" allow="passenger" speed="8.23" length="10.60" width="3.20" shape="146.02,149.69 146.16,149.77 146.85,150.22 147.51,150.73 148.13,151.28 148.72,151.87 149.27,152.49 149.78,153.15 150.23,153.84 150.63,154.54 150.96,155.26 151.24,155.99 151.43,156.73 151.56,157.47 151.60,158.20"/>
    </edge>
    <edge id=":C_35" function="internal">
        <lane id=":C_35_0" index="0" allow="passenger" speed="3.67" length="3.34" width="3.20" shape="142.95,149.16 143.04,149.24 143.18,149.41 143.29,149.58 143.36,149.75 143.40,149.92 143.40,150.08 143.36,150.25 143.29,150.42 143.18,150.59 143.04,150.76 142.86,150.93 142.65,151.09 142.40,151.26 142.12,151.43 141.80,151.60"/>
    </edge>
    <edge id=":E_0" function="internal">
        <lane id=":E_0_0" index="0" allow="passenger" speed="3.67" length="4.73" width="3.20" shape="300.00,148.40 300.32,148.57 300.60,148.74 300.85,148.91 301.06,149.07 301.24,149.24 301.38,149.41 301.49,149.58 301.56,149.75 301.60,149.92 301.60,150.08 301.56,150.25 301.49,150.42 301.38,150.59 301.24,150.76 301.06,150.93 300.85,151.09 300.60,151.26 300.32,151.43 300.00,151.60"/>
    </edge>
    <edge id=":N_0" function="internal">
        <lane id=":N_0_0" index="0" allow="passenger" speed="3.67" length="4.73" width="3.20" shape="151.60,300.00 151.43,300.32 151.26,300.60 151.09,300.85 150.93,301.06 150.76,301.24 150.59,301.38 150.42,301.49 150.25,301.56 150.08,301.60 149.92,301.60 149.75,301.56 149.58,301.49 149.41,301.38 149.24,301.24 149.07,301.06 148.91,300.85 148.74,300.60 148.57,300.32 148.40,300.00"/>
    </edge>
    <edge id=":S_0" function="internal">
        <lane id=":S_0_0" index="0" allow="passenger" speed="3.67" length="4.73" width="3.20" shape="148.40,0.00 148.57,-0.32 148.74,-0.60 148.91,-0.85 149.07,-1.06 149.24,-1.24 149.41,-1.38 149.58,-1.49 149.75,-1.56 149.92,-1.60 150.08,-1.60 150.25,-1.56 150.42,-1.49 150.59,-1.38 150.76,-1.24 150.93,-1.06 151.09,-0.85 151.26,-0.60 151.43,-0.32 151.60,0.00"/>
    </edge>
    <edge id=":W_0" function="internal">
        <lane id=":W_0_0" index="0" allow="passenger" speed="3.67" length="4.73" width="3.20" shape="0.00,151.60 -0.32,151.43 -0.60,151.26 -0.85,151.09 -1.06,150.93 -1.24,150.76 -1.38,150.59 -1.49,150.42 -1.56,150.25 -1.60,150.08 -1.60,149.92 -1.56,149.75 -1.49,149.58 -1.38,149.41 -1.24,149.24 -1.06,149.07 -0.85,148.91 -0.60,148.74 -0.32,148.57 0.00,148.40"/>
    </edge>

    <edge id="C2E" from="C" to="E" name="Main Street eastbound" priority="3">
        <lane id="C2E_0" index="0" allow="pedestrian" speed="13.89" length="141.80" width="2.00" shape="158.20,144.30 300.00,144.30"/>
        <lane id="C2E_1" index="1" allow="bicycle" speed="13.89" length="141.80" width="1.50" shape="158.20,146.05 300.00,146.05"/>
        <lane id="C2E_2" index="2" allow="passenger bicycle" speed="13.89" length="141.80" width="3.20" shape="158.20,148.40 300.00,148.40"/>
    </edge>
    <edge id="C2N" from="C" to="N" name="Oak Street northbound" priority="1">
        <lane id="C2N_0" index="0" allow="pedestrian" speed="13.89" length="141.80" width="2.00" shape="155.70,158.20 155.70,300.00"/>
        <lane id="C2N_1" index="1" allow="bicycle" speed="13.89" length="141.80" width="1.50" shape="153.95,158.20 153.95,300.00"/>
        <lane id="C2N_2" index="2" allow="passenger" speed="13.89" length="141.80" width="3.20" shape="151.60,158.20 151.60,300.00"/>
    </edge>
    <edge id="C2S" from="C" to="S" name="Oak Street southbound" priority="1">
        <lane id="C2S_0" index="0" allow="pedestrian" speed="13.89" length="141.80" width="2.00" shape="144.30,141.80 144.30,0.00"/>
        <lane id="C2S_1" index="1" allow="bicycle" speed="13.89" length="141.80" width="1.50" shape="146.05,141.80 146.05,0.00"/>
        <lane id="C2S_2" index="2" allow="passenger" speed="13.89" length="141.80" width="3.20" shape="148.40,141.80 148.40,0.00"/>
    </edge>
    <edge id="C2W" from="C" to="W" name="Main Street westbound" priority="3">
        <lane id="C2W_0" index="0" allow="pedestrian" speed="13.89" length="141.80" width="2.00" shape="141.80,155.70 0.00,155.70"/>
        <lane id="C2W_1" index="1" allow="bicycle" speed="13.89" length="141.80" width="1.50" shape="141.80,153.95 0.00,153.95"/>
        <lane id="C2W_2" index="2" allow="passenger" speed="13.89" length="141.80" width="3.20" shape="141.80,151.60 0.00,151.60"/>
    </edge>
    <edge id="E2C" from="E" to="C" name="Main Street westbound" priority="3">
        <lane id="E2C_0" index="0" allow="pedestrian" speed="13.89" length="141.80" width="2.00" shape="300.00,155.70 158.20,155.70"/>
        <lane id="E2C_1" index="1" allow="bicycle" speed="13.89" length="141.80" width="1.50" shape="300.00,153.95 158.20,153.95"/>
        <lane id="E2C_2" index="2" allow="passenger" speed="13.89" length="141.80" width="3.20" shape="300.00,151.60 158.20,151.60"/>
    </edge>
    <edge id="N2C" from="N" to="C" name="Oak Street southbound" priority="1">
        <lane id="N2C_0" index="0" allow="pedestrian" speed="13.89" length="141.80" width="2.00" shape="144.30,300.00 144.30,158.20"/>
        <lane id="N2C_1" index="1" allow="bicycle" speed="13.89" length="141.80" width="1.50" shape="146.05,300.00 146.05,158.20"/>
        <lane id="N2C_2" index="2" allow="passenger" speed="13.89" length="141.80" width="3.20" shape="148.40,300.00 148.40,158.20"/>
    </edge>
    <edge id="S2C" from="S" to="C" name="Oak Street northbound" priority="1">
        <lane id="S2C_0" index="0" allow="pedestrian" speed="13.89" length="141.80" width="2.00" shape="155.70,0.00 155.70,141.80"/>
        <lane id="S2C_1" index="1" allow="bicycle" speed="13.89" length="141.80" width="1.50" shape="153.95,0.00 153.95,141.80"/>
        <lane id="S2C_2" index="2" allow="passenger" speed="13.89" length="141.80" width="3.20" shape="151.60,0.00 151.60,141.80"/>
    </edge>
    <edge id="W2C" from="W" to="C" name="Main Street eastbound" priority="3">
        <lane id="W2C_0" index="0" allow="pedestrian" speed="13.89" length="141.80" width="2.00" shape="0.00,144.30 141.80,144.30"/>
        <lane id="W2C_1" index="1" allow="bicycle" speed="13.89" length="141.80" width="1.50" shape="0.00,146.05 141.80,146.05"/>
        <lane id="W2C_2" index="2" allow="passenger bicycle" speed="13.89" length="141.80" width="3.20" shape="0.00,148.40 141.80,148.40"/>
    </edge>

    <junction id="C" type="priority" x="150.00" y="150.00" incLanes="N2C_0 N2C_1 N2C_2 E2C_0 E2C_1 E2C_2 S2C_0 S2C_1 S2C_2 W2C_0 W2C_1 W2C_2" intLanes=":C_0_0 :C_1_0 :C_2_0 :C_3_0 :C_4_0 :C_5_0 :C_6_0 :C_7_0 :C_8_0 :C_28_0 :C_29_0 :C_11_0 :C_30_0 :C_31_0 :C_14_0 :C_15_0 :C_16_0 :C_17_0 :C_18_0 :C_19_0 :C_20_0 :C_21_0 :C_22_0 :C_32_0 :C_33_0 :C_25_0 :C_34_0 :C_35_0" shape="143.30,158.20 156.70,158.20 156.87,157.37 157.07,157.07 157.37,156.87 157.74,156.74 158.20,156.70 158.20,143.30 157.37,143.13 157.07,142.93 156.87,142.63 156.74,142.26 156.70,141.80 143.30,141.80 143.13,142.63 142.93,142.93 142.63,143.13 142.26,143.26 141.80,143.30 141.80,156.70 142.63,156.87 142.93,157.07 143.13,157.37 143.26,157.74">
        <request index="0"  response="0000000000000000000100000000" foes="0000000000010000000100000000" cont="0"/>
        <request index="1"  response="0111111000000000101100000000" foes="0111111010010000101100001000" cont="0"/>
        <request index="2"  response="0110110011111101101100010000" foes="0110110011111101101100011000" cont="0"/>
        <request index="3"  response="0000000000000000100100000110" foes="1000000010010000100100000110" cont="0"/>
        <request index="4"  response="0111110000000001101100000000" foes="0111110110010001101100000100" cont="0"/>
        <request index="5"  response="0110100001101001101100000000" foes="0110100001101011101100000000" cont="0"/>
        <request index="6"  response="0100000001000000010000000000" foes="0100000001000000010000000000" cont="0"/>
        <request index="7"  response="0000000000000000000000000000" foes="0000100000001000000000000000" cont="0"/>
        <request index="8"  response="0000000000000000000000000000" foes="0100100001011000010000111111" cont="0"/>
        <request index="9"  response="0111111000000000100000000000" foes="0111111011011000110000110110" cont="1"/>
        <request index="10" response="0000000000000000001100000000" foes="0100100001001000001101000000" cont="1"/>
        <request index="11" response="0000000000000000000000000000" foes="1100100011011000001000111110" cont="0"/>
        <request index="12" response="0011010000000000000000000000" foes="0011010111011000000000110100" cont="1"/>
        <request index="13" response="0010000000100000000000100000" foes="0010000000100000000000100000" cont="1"/>
        <request index="14" response="0000010000000000000000000000" foes="0000010000000000000000000100" cont="0"/>
        <request index="15" response="0010110000000001111110000000" foes="0010110000100001111110100100" cont="0"/>
        <request index="16" response="0110110001000001101100011011" foes="0110110001100001101100111111" cont="0"/>
        <request index="17" response="0010010000011000000000000000" foes="0010010000011010000000100100" cont="0"/>
        <request index="18" response="0110110000000001111100000000" foes="0110110000010001111101100100" cont="0"/>
        <request index="19" response="0110110000000001101000011010" foes="1110110000000001101000011010" cont="0"/>
        <request index="20" response="0001000000000001000000010000" foes="0001000000000001000000010000" cont="0"/>
        <request index="21" response="0000000000000000000000000000" foes="0000000000000000001000000010" cont="0"/>
        <request index="22" response="0000000000000000000000000000" foes="0001000011111101001000010110" cont="0"/>
        <request index="23" response="0010000000000000110110000000" foes="0011000011011001111110110110" cont="1"/>
        <request index="24" response="0000110000000000000000000000" foes="0000110100000001001000010010" cont="1"/>
        <request index="25" response="0000000000000000000000000000" foes="0000100011111011001000110110" cont="0"/>
        <request index="26" response="0000000000000000110100000000" foes="0000000011010000110101110110" cont="1"/>
        <request index="27" response="0000000010000000100000001000" foes="0000000010000000100000001000" cont="1"/>
    </junction>
    <junction id="E" type="priority" x="300.00" y="150.00" incLanes="C2E_0 C2E_1 C2E_2" intLanes=":E_0_0" shape="300.00,150.00 300.00,143.30 300.00,150.00">
        <request index="0" response="0" foes="0" cont="0"/>
    </junction>
    <junction id="N" type="priority" x="150.00" y="300.00" incLanes="C2N_0 C2N_1 C2N_2" intLanes=":N_0_0" shape="150.00,300.00 156.70,300.00 150.00,300.00">
        <request index="0" response="0" foes="0" cont="0"/>
    </junction>
    <junction id="S" type="priority" x="150.00" y="0.00" incLanes="C2S_0 C2S_1 C2S_2" intLanes=":S_0_0" shape="150.00,0.00 143.30,0.00 150.00,0.00">
        <request index="0" response="0" foes="0" cont="0"/>
    </junction>
    <junction id="W" type="priority" x="0.00" y="150.00" incLanes="C2W_0 C2W_1 C2W_2" intLanes=":W_0_0" shape="0.00,150.00 0.00,156.70 0.00,150.00">
        <request index="0" response="0" foes="0" cont="0"/>
    </junction>

    <junction id=":C_28_0" type="internal" x="149.97" y="150.00" incLanes=":C_9_0 :C_23_0 W2C_1 W2C_2" intLanes=":C_32_0 :C_1_0 :C_2_0 :C_4_0 :C_5_0 :C_11_0 :C_15_0 :C_16_0 :C_18_0 :C_19_0 :C_20_0 :C_21_0 :C_22_0 :C_23_0 :C_24_0 :C_25_0"/>
    <junction id=":C_29_0" type="internal" x="152.96" y="153.58" incLanes=":C_10_0 E2C_1" intLanes=":C_6_0 :C_8_0 :C_9_0 :C_15_0 :C_18_0 :C_23_0 :C_26_0"/>
    <junction id=":C_30_0" type="internal" x="153.98" y="150.31" incLanes=":C_12_0 :C_23_0 W2C_1 W2C_2" intLanes=":C_32_0 :C_1_0 :C_2_0 :C_4_0 :C_5_0 :C_15_0 :C_16_0 :C_18_0 :C_19_0 :C_20_0 :C_21_0 :C_22_0 :C_23_0 :C_24_0 :C_25_0"/>
    <junction id=":C_31_0" type="internal" x="157.05" y="150.84" incLanes=":C_13_0 N2C_1 N2C_2 S2C_1 S2C_2 W2C_1 W2C_2" intLanes=":C_2_0 :C_5_0 :C_14_0 :C_17_0 :C_22_0 :C_25_0"/>
    <junction id=":C_32_0" type="internal" x="150.03" y="150.00" incLanes=":C_23_0 E2C_1 E2C_2" intLanes=":C_1_0 :C_2_0 :C_4_0 :C_5_0 :C_6_0 :C_7_0 :C_8_0 :C_9_0 :C_10_0 :C_11_0 :C_15_0 :C_16_0 :C_18_0 :C_19_0 :C_25_0"/>
    <junction id=":C_33_0" type="internal" x="147.04" y="146.42" incLanes=":C_24_0 W2C_1" intLanes=":C_1_0 :C_4_0 :C_9_0 :C_12_0 :C_20_0 :C_22_0 :C_23_0"/>
    <junction id=":C_34_0" type="internal" x="146.02" y="149.69" incLanes=":C_26_0 E2C_1 E2C_2" intLanes=":C_1_0 :C_2_0 :C_4_0 :C_5_0 :C_6_0 :C_7_0 :C_8_0 :C_9_0 :C_10_0 :C_11_0 :C_15_0 :C_16_0 :C_18_0 :C_19_0"/>
    <junction id=":C_35_0" type="internal" x="142.95" y="149.16" incLanes=":C_27_0 E2C_1 E2C_2 N2C_1 N2C_2 S2C_1 S2C_2" intLanes=":C_0_0 :C_3_0 :C_8_0 :C_11_0 :C_16_0 :C_19_0"/>

    <connection from="C2E" to="E2C" fromLane="2" toLane="2" via=":E_0_0" dir="t" state="M"/>
    <connection from="C2N" to="N2C" fromLane="2" toLane="2" via=":N_0_0" dir="t" state="M"/>
    <connection from="C2S" to="S2C" fromLane="2" toLane="2" via=":S_0_0" dir="t" state="M"/>
    <connection from="C2W" to="W2C" fromLane="2" toLane="2" via=":W_0_0" dir="t" state="M"/>
    <connection from="E2C" to="C2N" fromLane="1" toLane="1" via=":C_7_0" dir="r" state="M"/>
    <connection from="E2C" to="C2W" fromLane="1" toLane="1" via=":C_8_0" dir="s" state="M"/>
    <connection from="E2C" to="C2S" fromLane="1" toLane="1" via=":C_9_0" dir="l" state="m"/>
    <connection from="E2C" to="C2N" fromLane="2" toLane="2" via=":C_10_0" dir="r" state="m"/>
    <connection from="E2C" to="C2W" fromLane="2" toLane="2" via=":C_11_0" dir="s" state="M"/>
    <connection from="E2C" to="C2S" fromLane="2" toLane="2" via=":C_12_0" dir="l" state="m"/>
    <connection from="E2C" to="C2E" fromLane="2" toLane="2" via=":C_13_0" dir="t" state="m"/>
    <connection from="N2C" to="C2W" fromLane="1" toLane="1" via=":C_0_0" dir="r" state="m"/>
    <connection from="N2C" to="C2S" fromLane="1" toLane="1" via=":C_1_0" dir="s" state="m"/>
    <connection from="N2C" to="C2E" fromLane="1" toLane="1" via=":C_2_0" dir="l" state="m"/>
    <connection from="N2C" to="C2W" fromLane="2" toLane="2" via=":C_3_0" dir="r" state="m"/>
    <connection from="N2C" to="C2S" fromLane="2" toLane="2" via=":C_4_0" dir="s" state="m"/>
    <connection from="N2C" to="C2E" fromLane="2" toLane="2" via=":C_5_0" dir="l" state="m"/>
    <connection from="N2C" to="C2N" fromLane="2" toLane="2" via=":C_6_0" dir="t" state="m"/>
    <connection from="S2C" to="C2E" fromLane="1" toLane="1" via=":C_14_0" dir="r" state="m"/>
    <connection from="S2C" to="C2N" fromLane="1" toLane="1" via=":C_15_0" dir="s" state="m"/>
    <connection from="S2C" to="C2W" fromLane="1" toLane="1" via=":C_16_0" dir="l" state="m"/>
    <connection from="S2C" to="C2E" fromLane="2" toLane="2" via=":C_17_0" dir="r" state="m"/>
    <connection from="S2C" to="C2N" fromLane="2" toLane="2" via=":C_18_0" dir="s" state="m"/>
    <connection from="S2C" to="C2W" fromLane="2" toLane="2" via=":C_19_0" dir="l" state="m"/>
    <connection from="S2C" to="C2S" fromLane="2" toLane="2" via=":C_20_0" dir="t" state="m"/>
    <connection from="W2C" to="C2S" fromLane="1" toLane="1" via=":C_21_0" dir="r" state="M"/>
    <connection from="W2C" to="C2E" fromLane="1" toLane="1" via=":C_22_0" dir="s" state="M"/>
    <connection from="W2C" to="C2N" fromLane="1" toLane="1" via=":C_23_0" dir="l" state="m"/>
    <connection from="W2C" to="C2S" fromLane="2" toLane="2" via=":C_24_0" dir="r" state="m"/>
    <connection from="W2C" to="C2E" fromLane="2" toLane="2" via=":C_25_0" dir="s" state="M"/>
    <connection from="W2C" to="C2N" fromLane="2" toLane="2" via=":C_26_0" dir="l" state="m"/>
    <connection from="W2C" to="C2W" fromLane="2" toLane="2" via=":C_27_0" dir="t" state="m"/>

    <connection from=":C_0" to="C2W" fromLane="0" toLane="1" dir="r" state="M"/>
    <connection from=":C_1" to="C2S" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":C_2" to="C2E" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":C_3" to="C2W" fromLane="0" toLane="2" dir="r" state="M"/>
    <connection from=":C_4" to="C2S" fromLane="0" toLane="2" dir="s" state="M"/>
    <connection from=":C_5" to="C2E" fromLane="0" toLane="2" dir="l" state="M"/>
    <connection from=":C_6" to="C2N" fromLane="0" toLane="2" dir="t" state="M"/>
    <connection from=":C_7" to="C2N" fromLane="0" toLane="1" dir="r" state="M"/>
    <connection from=":C_8" to="C2W" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":C_9" to="C2S" fromLane="0" toLane="1" via=":C_28_0" dir="l" state="m"/>
    <connection from=":C_28" to="C2S" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":C_10" to="C2N" fromLane="0" toLane="2" via=":C_29_0" dir="r" state="m"/>
    <connection from=":C_29" to="C2N" fromLane="0" toLane="2" dir="r" state="M"/>
    <connection from=":C_11" to="C2W" fromLane="0" toLane="2" dir="s" state="M"/>
    <connection from=":C_12" to="C2S" fromLane="0" toLane="2" via=":C_30_0" dir="l" state="m"/>
    <connection from=":C_30" to="C2S" fromLane="0" toLane="2" dir="l" state="M"/>
    <connection from=":C_13" to="C2E" fromLane="0" toLane="2" via=":C_31_0" dir="t" state="m"/>
    <connection from=":C_31" to="C2E" fromLane="0" toLane="2" dir="t" state="M"/>
    <connection from=":C_14" to="C2E" fromLane="0" toLane="1" dir="r" state="M"/>
    <connection from=":C_15" to="C2N" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":C_16" to="C2W" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":C_17" to="C2E" fromLane="0" toLane="2" dir="r" state="M"/>
    <connection from=":C_18" to="C2N" fromLane="0" toLane="2" dir="s" state="M"/>
    <connection from=":C_19" to="C2W" fromLane="0" toLane="2" dir="l" state="M"/>
    <connection from=":C_20" to="C2S" fromLane="0" toLane="2" dir="t" state="M"/>
    <connection from=":C_21" to="C2S" fromLane="0" toLane="1" dir="r" state="M"/>
    <connection from=":C_22" to="C2E" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":C_23" to="C2N" fromLane="0" toLane="1" via=":C_32_0" dir="l" state="m"/>
    <connection from=":C_32" to="C2N" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":C_24" to="C2S" fromLane="0" toLane="2" via=":C_33_0" dir="r" state="m"/>
    <connection from=":C_33" to="C2S" fromLane="0" toLane="2" dir="r" state="M"/>
    <connection from=":C_25" to="C2E" fromLane="0" toLane="2" dir="s" state="M"/>
    <connection from=":C_26" to="C2N" fromLane="0" toLane="2" via=":C_34_0" dir="l" state="m"/>
    <connection from=":C_34" to="C2N" fromLane="0" toLane="2" dir="l" state="M"/>
    <connection from=":C_27" to="C2W" fromLane="0" toLane="2" via=":C_35_0" dir="t" state="m"/>
    <connection from=":C_35" to="C2W" fromLane="0" toLane="2" dir="t" state="M"/>
    <connection from=":E_0" to="E2C" fromLane="0" toLane="2" dir="t" state="M"/>
    <connection from=":N_0" to="N2C" fromLane="0" toLane="2" dir="t" state="M"/>
    <connection from=":S_0" to="S2C" fromLane="0" toLane="2" dir="t" state="M"/>
    <connection from=":W_0" to="W2C" fromLane="0" toLane="2" dir="t" state="M"/>

</net>
