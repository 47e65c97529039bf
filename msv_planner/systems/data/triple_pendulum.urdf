<robot name="triple_pendulum">
<link name="base_link"/>
<link name="link1"><collision><origin xyz="0.5 0 0"/><geometry><box size="1.0 0.1 0.1"/></geometry></collision></link>
<joint name="joint1" type="continuous"><parent link="base_link"/><child link="link1"/><origin xyz="0.0 0 0"/><axis xyz="0 0 1"/></joint>
<link name="link2"><collision><origin xyz="0.5 0 0"/><geometry><box size="1.0 0.1 0.1"/></geometry></collision></link>
<joint name="joint2" type="continuous"><parent link="link1"/><child link="link2"/><origin xyz="1.0 0 0"/><axis xyz="0 0 1"/></joint>
<link name="link3"><collision><origin xyz="0.5 0 0"/><geometry><box size="1.0 0.1 0.1"/></geometry></collision></link>
<joint name="joint3" type="continuous"><parent link="link2"/><child link="link3"/><origin xyz="1.0 0 0"/><axis xyz="0 0 1"/></joint>
</robot>
