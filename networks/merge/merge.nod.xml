<?xml version="1.0" encoding="UTF-8"?>
<!-- Highway on-ramp nodes: main line M0 to M1 through merge node Z (type
     zipper), on-ramp starting at R0. Use with merge.edg.xml and merge.con.xml. -->
<nodes xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/nodes_file.xsd">
    <node id="M0" x="-400.0" y="0.0" type="dead_end"/>
    <node id="Z" x="0.0" y="0.0" type="zipper"/>
    <node id="M1" x="400.0" y="0.0" type="dead_end"/>
    <node id="R0" x="-250.0" y="-60.0" type="dead_end"/>
</nodes>
