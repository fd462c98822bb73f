<?xml version="1.0" encoding="UTF-8"?>
<!-- 4-arm single-lane roundabout edges. Arms: 1 lane, 13.89 m/s, from the
     dead ends to the ring nodes and back. Ring: radius 20 m around (0,0),
     counter-clockwise (right-hand traffic), 1 lane, 8.33 m/s, arc shapes.
     The roundabout element gives circulating traffic right of way. -->
<edges xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/edges_file.xsd">
    <!-- arms -->
    <edge id="N2RN" from="N" to="RN" numLanes="1" speed="13.89" priority="1"/>
    <edge id="RN2N" from="RN" to="N" numLanes="1" speed="13.89" priority="1"/>
    <edge id="W2RW" from="W" to="RW" numLanes="1" speed="13.89" priority="1"/>
    <edge id="RW2W" from="RW" to="W" numLanes="1" speed="13.89" priority="1"/>
    <edge id="S2RS" from="S" to="RS" numLanes="1" speed="13.89" priority="1"/>
    <edge id="RS2S" from="RS" to="S" numLanes="1" speed="13.89" priority="1"/>
    <edge id="E2RE" from="E" to="RE" numLanes="1" speed="13.89" priority="1"/>
    <edge id="RE2E" from="RE" to="E" numLanes="1" speed="13.89" priority="1"/>
    <!-- ring, counter-clockwise -->
    <edge id="RE2RN" from="RE" to="RN" numLanes="1" speed="8.33" priority="2" shape="20.00,0.00 19.32,5.18 17.32,10.00 14.14,14.14 10.00,17.32 5.18,19.32 0.00,20.00"/>
    <edge id="RN2RW" from="RN" to="RW" numLanes="1" speed="8.33" priority="2" shape="0.00,20.00 -5.18,19.32 -10.00,17.32 -14.14,14.14 -17.32,10.00 -19.32,5.18 -20.00,0.00"/>
    <edge id="RW2RS" from="RW" to="RS" numLanes="1" speed="8.33" priority="2" shape="-20.00,0.00 -19.32,-5.18 -17.32,-10.00 -14.14,-14.14 -10.00,-17.32 -5.18,-19.32 0.00,-20.00"/>
    <edge id="RS2RE" from="RS" to="RE" numLanes="1" speed="8.33" priority="2" shape="0.00,-20.00 5.18,-19.32 10.00,-17.32 14.14,-14.14 17.32,-10.00 19.32,-5.18 20.00,0.00"/>
    <roundabout nodes="RN RW RS RE" edges="RE2RN RN2RW RW2RS RS2RE"/>
</edges>
