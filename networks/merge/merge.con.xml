<?xml version="1.0" encoding="UTF-8"?>
<!-- Highway on-ramp connections at Z: main line keeps its lanes, the ramp
     lane zips into the right main lane (lane 0). -->
<connections xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/connections_file.xsd">
    <connection from="main_in" to="main_out" fromLane="0" toLane="0"/>
    <connection from="main_in" to="main_out" fromLane="1" toLane="1"/>
    <connection from="ramp" to="main_out" fromLane="0" toLane="0"/>
</connections>
