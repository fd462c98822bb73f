<!-- The ring (one lane each way round, clockwise) and the arms; built with netconvert (no turnarounds). -->
<edges>
  <edge id="AB" from="A" to="B" numLanes="1" speed="13.9"/>
  <edge id="BC" from="B" to="C" numLanes="1" speed="13.9"/>
  <edge id="CD" from="C" to="D" numLanes="1" speed="13.9"/>
  <edge id="DA" from="D" to="A" numLanes="1" speed="13.9"/>
  <edge id="inA" from="As" to="A" numLanes="1" speed="13.9"/>
  <edge id="outA" from="A" to="As" numLanes="1" speed="13.9"/>
  <edge id="inB" from="Bs" to="B" numLanes="1" speed="13.9"/>
  <edge id="outB" from="B" to="Bs" numLanes="1" speed="13.9"/>
  <edge id="inC" from="Cs" to="C" numLanes="1" speed="13.9"/>
  <edge id="outC" from="C" to="Cs" numLanes="1" speed="13.9"/>
  <edge id="inD" from="Ds" to="D" numLanes="1" speed="13.9"/>
  <edge id="outD" from="D" to="Ds" numLanes="1" speed="13.9"/>
</edges>
