<!--
  An example vehicle for sloshsim.analog.build_many: a small rocket stage on a test stand.

  The body "hull" is a 3 m long, 0.4 m wide stage standing on the stand's gimbal at the
  origin (its frame: MuJoCo Z up the stage axis, the hull's bottom at the gimbal).  The
  stand lets it sway along Y (slide joint "sway") and pitch about X (hinge "pitch"), each
  held by a spring with a little damping: sway at about 8 rad/s, pitch at about 6 rad/s
  (the default tank's first slosh mode is at 11 rad/s).  The sway spring's rest position
  is 2 cm off the start (springref), so the stage is released from a push and its
  liquid sloshes without any control.  Motors "push" (N, on sway) and "gimbal" (N m, on
  pitch) are there for a controller (data.ctrl).

  Tanks ride on the hull (Mount(..., target="hull", pos=...)), offsets in the hull's
  frame: the sites "fwd_mount" (2.2 m up) and "aft_mount" (0.6 m up) mark two places for
  a tank's bottom centre.  The dry stage is 500 kg with its c.g. 1.4 m above the gimbal.
-->
<mujoco model="sloshsim_rocket">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="RK4" gravity="0 0 -9.81"/>
  <visual>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.5 0.5 0.5" specular="0.1 0.1 0.1"/>
  </visual>
  <asset>
    <material name="hull" rgba="0.82 0.84 0.88 0.25"/>
    <material name="stand" rgba="0.25 0.27 0.3 1"/>
  </asset>
  <worldbody>
    <light name="key" pos="2 -3 6" dir="-0.3 0.5 -1" directional="true" diffuse="0.55 0.55 0.55"/>
    <geom name="pad" type="plane" size="3 3 0.01" pos="0 0 -0.3" rgba="0.8 0.8 0.8 1"
          contype="0" conaffinity="0"/>
    <geom name="stand" type="cylinder" size="0.1 0.15" pos="0 0 -0.15" material="stand"
          contype="0" conaffinity="0"/>
    <body name="hull">
      <joint name="sway" type="slide" axis="0 1 0" stiffness="3.2e4" springref="0.02" damping="160"/>
      <joint name="pitch" type="hinge" axis="1 0 0" stiffness="6e4" damping="600"/>
      <inertial pos="0 0 1.4" mass="500" diaginertia="400 400 10"/>
      <geom name="shell" type="cylinder" size="0.2 1.5" pos="0 0 1.5" material="hull"
            contype="0" conaffinity="0"/>
      <geom name="nose" type="capsule" size="0.2 0.05" pos="0 0 3.0" material="hull"
            contype="0" conaffinity="0"/>
      <site name="fwd_mount" pos="0 0 2.2"/>
      <site name="aft_mount" pos="0 0 0.6"/>
    </body>
  </worldbody>
  <actuator>
    <motor name="push" joint="sway" gear="1"/>
    <motor name="gimbal" joint="pitch" gear="1"/>
  </actuator>
</mujoco>
