<robot name="bad">
  <link name="a"/>
  <link name="b"/>
  <joint name="j" type="floating"><parent link="a"/><child link="b"/></joint>
  <joint name="k" type="revolute"><parent link="b"/><child link="c"/><axis xyz="0 0 0"/><limit lower="1" upper="-1" effort="-1" velocity="nan"/></joint>
</robot>
