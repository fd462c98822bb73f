<?xml version="1.0" encoding="UTF-8"?>
<!-- 4-arm single-lane roundabout nodes: ring nodes RN, RW, RS, RE on a
     radius-20 m circle around (0,0); arm end nodes N, W, S, E (dead ends)
     200 m from the centre. Use with roundabout.edg.xml. -->
<nodes xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/nodes_file.xsd">
    <node id="RN" x="0.0" y="20.0" type="priority"/>
    <node id="RW" x="-20.0" y="0.0" type="priority"/>
    <node id="RS" x="0.0" y="-20.0" type="priority"/>
    <node id="RE" x="20.0" y="0.0" type="priority"/>
    <node id="N" x="0.0" y="200.0" type="dead_end"/>
    <node id="W" x="-200.0" y="0.0" type="dead_end"/>
    <node id="S" x="0.0" y="-200.0" type="dead_end"/>
    <node id="E" x="200.0" y="0.0" type="dead_end"/>
</nodes>
