<?xml version="1.0" encoding="UTF-8"?>
<!-- A straight urban road, 400 m long, running east. -->
<nodes>
    <node id="west" x="0.0" y="0.0" type="priority"/>
    <node id="east" x="400.0" y="0.0" type="priority"/>
</nodes>
