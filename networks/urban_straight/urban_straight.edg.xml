<?xml version="1.0" encoding="UTF-8"?>
<!-- Each direction: sidewalk (lane 0), bike lane (lane 1), two car lanes (lanes 2, 3).
     Car lanes are shared with bicycles (urban streets without a ban), the bike lane is bicycle-only. -->
<edges>
    <edge id="E0" from="west" to="east" numLanes="4" priority="2" speed="13.89" name="Main Street eastbound">
        <lane index="0" allow="pedestrian" width="2.0"/>
        <lane index="1" allow="bicycle" width="1.5"/>
        <lane index="2" allow="passenger bicycle" width="3.2"/>
        <lane index="3" allow="passenger bicycle" width="3.2"/>
    </edge>
    <edge id="W0" from="east" to="west" numLanes="4" priority="2" speed="13.89" name="Main Street westbound">
        <lane index="0" allow="pedestrian" width="2.0"/>
        <lane index="1" allow="bicycle" width="1.5"/>
        <lane index="2" allow="passenger bicycle" width="3.2"/>
        <lane index="3" allow="passenger bicycle" width="3.2"/>
    </edge>
</edges>
