<?xml version="1.0" encoding="UTF-8"?>
<!-- Highway on-ramp edges: 2-lane main line (27.78 m/s) in and out of the
     merge node Z, and a 1-lane on-ramp (22.22 m/s) joining at Z. -->
<edges xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/edges_file.xsd">
    <edge id="main_in" from="M0" to="Z" numLanes="2" speed="27.78" priority="3"/>
    <edge id="ramp" from="R0" to="Z" numLanes="1" speed="22.22" priority="1"/>
    <edge id="main_out" from="Z" to="M1" numLanes="2" speed="27.78" priority="3"/>
</edges>
