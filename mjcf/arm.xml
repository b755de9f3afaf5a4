<!--
  A small arm that carries a glass of liquid (scripts/arm_carry.py).

  A base hinge about the vertical Z at the top of the pedestal turns the whole arm (the
  turret, body "turret"); three hinges about the turret's X (shoulder, elbow, wrist) move
  the hand in the turret's vertical plane, which contains the slosh model's excitation axis
  (the turret's Y) and the tank axis (Z).  With the base at 0 that plane is the world's Y-Z
  plane.  The hand moves in 3-D and keeps the flange level whatever the base does: the
  three pitch hinges alone tilt it, so shoulder + elbow + wrist = 0 holds the glass
  upright, and the base turns the glass about its own (vertical) axis.  The joints, in qpos
  order: base, shoulder, elbow, wrist.  Motors take joint torques; the script's controller
  computes them.  The hand carries a tool flange (body "tool") behind a force/torque sensor
  at its site "ft"; the flange's site "mount" is where sloshsim attaches the tank (its
  bottom centre).

  Links: upper arm 0.40 m, forearm 0.35 m, hand 0.06 m; the shoulder is 0.55 m above the
  floor, on the base axis.  Masses are those of a light arm (turret 1.0, upper arm 2.0,
  forearm 1.2, hand 0.2 kg; the flange 0.05 kg).
-->
<mujoco model="sloshsim_arm">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="RK4" gravity="0 0 -9.81"/>
  <visual>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.5 0.5 0.5" specular="0.1 0.1 0.1"/>
  </visual>
  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="1 1 1" rgb2="0.78 0.83 0.9"
             width="64" height="64"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.88 0.88 0.88" rgb2="0.76 0.76 0.78"
             width="128" height="128"/>
    <material name="floor" texture="grid" texrepeat="8 8" reflectance="0"/>
    <material name="link" rgba="0.45 0.5 0.58 1"/>
    <material name="joint" rgba="0.25 0.27 0.3 1"/>
  </asset>
  <worldbody>
    <light name="key" pos="0.5 -0.8 2.0" dir="-0.2 0.4 -1" directional="true" diffuse="0.55 0.55 0.55"/>
    <geom name="floor" type="plane" size="2 2 0.01" material="floor" contype="0" conaffinity="0"/>
    <geom name="pedestal" type="cylinder" size="0.07 0.275" pos="0 0 0.275" material="joint"
          contype="0" conaffinity="0"/>
    <body name="turret" pos="0 0 0.55">
      <joint name="base" type="hinge" axis="0 0 1"/>
      <inertial pos="0 0 -0.02" mass="1.0" diaginertia="0.004 0.004 0.004"/>
      <geom name="turret_drum" type="cylinder" size="0.075 0.02" pos="0 0 -0.02" material="link"
            contype="0" conaffinity="0"/>
      <body name="upper_arm" pos="0 0 0">
        <joint name="shoulder" type="hinge" axis="1 0 0"/>
        <inertial pos="0 0.2 0" mass="2.0" diaginertia="0.03 0.004 0.03"/>
        <geom name="shoulder_cap" type="cylinder" size="0.05 0.04" euler="0 1.5708 0" material="joint"
              contype="0" conaffinity="0"/>
        <geom name="upper_link" type="capsule" fromto="0 0 0 0 0.40 0" size="0.03" material="link"
              contype="0" conaffinity="0"/>
        <body name="forearm" pos="0 0.40 0">
          <joint name="elbow" type="hinge" axis="1 0 0"/>
          <inertial pos="0 0.175 0" mass="1.2" diaginertia="0.013 0.002 0.013"/>
          <geom name="elbow_cap" type="cylinder" size="0.04 0.035" euler="0 1.5708 0" material="joint"
                contype="0" conaffinity="0"/>
          <geom name="fore_link" type="capsule" fromto="0 0 0 0 0.35 0" size="0.025" material="link"
                contype="0" conaffinity="0"/>
          <body name="hand" pos="0 0.35 0">
            <joint name="wrist" type="hinge" axis="1 0 0"/>
            <inertial pos="0 0.02 0" mass="0.2" diaginertia="0.0002 0.0002 0.0002"/>
            <geom name="wrist_cap" type="cylinder" size="0.03 0.03" euler="0 1.5708 0" material="joint"
                  contype="0" conaffinity="0"/>
            <!-- The tool flange, welded to the hand behind a wrist force/torque sensor (as on a
                 real arm: the sensor sits between the flange and the tool, not across the joint,
                 so it does not feel the wrist motor). -->
            <body name="tool" pos="0 0.04 0">
              <inertial pos="0 0.02 0.01" mass="0.05" diaginertia="0.00005 0.00005 0.00005"/>
              <geom name="palm" type="box" size="0.07 0.07 0.006" pos="0 0.03 0.01" material="link"
                    contype="0" conaffinity="0"/>
              <site name="ft" pos="0 0 0" size="0.01" rgba="0.2 0.8 0.3 1"/>
              <site name="mount" pos="0 0.03 0.016" size="0.006" rgba="0.9 0.6 0.1 1"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="base" joint="base" ctrllimited="false"/>
    <motor name="shoulder" joint="shoulder" ctrllimited="false"/>
    <motor name="elbow" joint="elbow" ctrllimited="false"/>
    <motor name="wrist" joint="wrist" ctrllimited="false"/>
  </actuator>
  <sensor>
    <!-- What the hand exerts on the tool and everything on it (the glass, the liquid), at the
         sensor's site, in the tool's frame. -->
    <force name="wrist_force" site="ft"/>
    <torque name="wrist_torque" site="ft"/>
  </sensor>
</mujoco>
