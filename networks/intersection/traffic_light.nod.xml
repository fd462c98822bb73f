<?xml version="1.0" encoding="UTF-8"?>
<!-- 4-way intersection nodes, variant: centre node C signalized (netconvert's own program; signals: actuated makes it actuated).
     Arms 200 m to dead-end nodes N, S, E, W. Use with intersection.edg.xml. -->
<nodes xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/nodes_file.xsd">
    <node id="C" x="0.0" y="0.0" type="traffic_light"/>
    <node id="N" x="0.0" y="200.0" type="dead_end"/>
    <node id="S" x="0.0" y="-200.0" type="dead_end"/>
    <node id="E" x="200.0" y="0.0" type="dead_end"/>
    <node id="W" x="-200.0" y="0.0" type="dead_end"/>
</nodes>
