<!-- Every vehicle drives three sides of the block (enter at one junction, leave at the one
     before it): about 700 veh/h per arm, random departures (the seed decides), far more than
     the ring carries once it queues. -->
<routes>
  <route id="rA" edges="inA AB BC CD outD"/>
  <route id="rB" edges="inB BC CD DA outA"/>
  <route id="rC" edges="inC CD DA AB outB"/>
  <route id="rD" edges="inD DA AB BC outC"/>
  <flow id="fA" begin="0" end="600" probability="0.19" route="rA"/>
  <flow id="fB" begin="0" end="600" probability="0.19" route="rB"/>
  <flow id="fC" begin="0" end="600" probability="0.19" route="rC"/>
  <flow id="fD" begin="0" end="600" probability="0.19" route="rD"/>
</routes>
