<?xml version="1.0" encoding="UTF-8"?>
<!-- Road lanes: sidewalk (0), bike lane (1), car lane shared with bicycles (2) per direction.
     The driveway is one lane each way, shared by cars and bicycles; it yields to the road. -->
<edges>
    <edge id="W2M" from="W" to="M" numLanes="3" priority="3" speed="13.89" name="Elm Road eastbound">
        <lane index="0" allow="pedestrian" width="2.0"/>
        <lane index="1" allow="bicycle" width="1.5"/>
        <lane index="2" allow="passenger bicycle" width="3.2"/>
    </edge>
    <edge id="M2E" from="M" to="E" numLanes="3" priority="3" speed="13.89" name="Elm Road eastbound">
        <lane index="0" allow="pedestrian" width="2.0"/>
        <lane index="1" allow="bicycle" width="1.5"/>
        <lane index="2" allow="passenger bicycle" width="3.2"/>
    </edge>
    <edge id="E2M" from="E" to="M" numLanes="3" priority="3" speed="13.89" name="Elm Road westbound">
        <lane index="0" allow="pedestrian" width="2.0"/>
        <lane index="1" allow="bicycle" width="1.5"/>
        <lane index="2" allow="passenger bicycle" width="3.2"/>
    </edge>
    <edge id="M2W" from="M" to="W" numLanes="3" priority="3" speed="13.89" name="Elm Road westbound">
        <lane index="0" allow="pedestrian" width="2.0"/>
        <lane index="1" allow="bicycle" width="1.5"/>
        <lane index="2" allow="passenger bicycle" width="3.2"/>
    </edge>
    <edge id="D2M" from="D" to="M" numLanes="1" priority="1" speed="13.89" name="driveway out">
        <lane index="0" allow="bicycle passenger" width="3.0"/>
    </edge>
    <edge id="M2D" from="M" to="D" numLanes="1" priority="1" speed="13.89" name="driveway in">
        <lane index="0" allow="bicycle passenger" width="3.0"/>
    </edge>
</edges>
