<?xml version="1.0" encoding="UTF-8"?>
<!-- A straight two-way road with a driveway (a midblock minor junction) on its south side. -->
<nodes>
    <node id="W" x="0.0" y="0.0" type="priority"/>
    <node id="M" x="150.0" y="0.0" type="priority"/>
    <node id="E" x="400.0" y="0.0" type="priority"/>
    <node id="D" x="150.0" y="-40.0" type="priority"/>
</nodes>
