<!-- Four right_before_left junctions around a 60 m block (ring A-B-C-D), an arm in and out at each. -->
<nodes>
  <node id="A" x="0" y="0" type="right_before_left"/>
  <node id="B" x="60" y="0" type="right_before_left"/>
  <node id="C" x="60" y="60" type="right_before_left"/>
  <node id="D" x="0" y="60" type="right_before_left"/>
  <node id="As" x="0" y="-200"/> <node id="Bs" x="260" y="0"/>
  <node id="Cs" x="60" y="260"/> <node id="Ds" x="-200" y="60"/>
</nodes>
