<?xml version="1.0" encoding="UTF-8"?>
<!-- A four-leg urban intersection: Main Street (west-east) has priority, Oak Street (south-north)
     yields (minor links of a priority junction). -->
<nodes>
    <node id="C" x="0.0" y="0.0" type="priority"/>
    <node id="W" x="-150.0" y="0.0" type="priority"/>
    <node id="E" x="150.0" y="0.0" type="priority"/>
    <node id="N" x="0.0" y="150.0" type="priority"/>
    <node id="S" x="0.0" y="-150.0" type="priority"/>
</nodes>
