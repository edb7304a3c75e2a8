<?xml version="1.0" encoding="UTF-8"?>
<!-- Every leg: sidewalk (lane 0), bike lane (lane 1), car lane (lane 2) per direction. Main Street
     eastbound's car lane is shared with bicycles (a bicyclist riding straight on, left of a car that
     turns left: FARS 210 same direction). -->
<edges>
    <edge id="W2C" from="W" to="C" numLanes="3" priority="3" speed="13.89" name="Main Street eastbound">
        <lane index="0" allow="pedestrian" width="2.0"/>
        <lane index="1" allow="bicycle" width="1.5"/>
        <lane index="2" allow="passenger bicycle" width="3.2"/>
    </edge>
    <edge id="C2E" from="C" to="E" numLanes="3" priority="3" speed="13.89" name="Main Street eastbound">
        <lane index="0" allow="pedestrian" width="2.0"/>
        <lane index="1" allow="bicycle" width="1.5"/>
        <lane index="2" allow="passenger bicycle" width="3.2"/>
    </edge>
    <edge id="E2C" from="E" to="C" numLanes="3" priority="3" speed="13.89" name="Main Street westbound">
        <lane index="0" allow="pedestrian" width="2.0"/>
        <lane index="1" allow="bicycle" width="1.5"/>
        <lane index="2" allow="passenger" width="3.2"/>
    </edge>
    <edge id="C2W" from="C" to="W" numLanes="3" priority="3" speed="13.89" name="Main Street westbound">
        <lane index="0" allow="pedestrian" width="2.0"/>
        <lane index="1" allow="bicycle" width="1.5"/>
        <lane index="2" allow="passenger" width="3.2"/>
    </edge>
    <edge id="N2C" from="N" to="C" numLanes="3" priority="1" speed="13.89" name="Oak Street southbound">
        <lane index="0" allow="pedestrian" width="2.0"/>
        <lane index="1" allow="bicycle" width="1.5"/>
        <lane index="2" allow="passenger" width="3.2"/>
    </edge>
    <edge id="C2S" from="C" to="S" numLanes="3" priority="1" speed="13.89" name="Oak Street southbound">
        <lane index="0" allow="pedestrian" width="2.0"/>
        <lane index="1" allow="bicycle" width="1.5"/>
        <lane index="2" allow="passenger" width="3.2"/>
    </edge>
    <edge id="S2C" from="S" to="C" numLanes="3" priority="1" speed="13.89" name="Oak Street northbound">
        <lane index="0" allow="pedestrian" width="2.0"/>
        <lane index="1" allow="bicycle" width="1.5"/>
        <lane index="2" allow="passenger" width="3.2"/>
    </edge>
    <edge id="C2N" from="C" to="N" numLanes="3" priority="1" speed="13.89" name="Oak Street northbound">
        <lane index="0" allow="pedestrian" width="2.0"/>
        <lane index="1" allow="bicycle" width="1.5"/>
        <lane index="2" allow="passenger" width="3.2"/>
    </edge>
</edges>
