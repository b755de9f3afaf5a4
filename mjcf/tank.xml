<!--
  Bauer's (1966) nonlinear slosh analog: one tank with one slosh mass point.

  Axes: MuJoCo is z-up.  The paper's (x, y, z) map to MuJoCo's (X, Y, Z) by
  (x, y, z) -> (-Z, Y, X): the excitation axis (paper y) is MuJoCo Y, the
  perpendicular lateral axis (paper z) is MuJoCo X, and the slosh mass rises
  along +Z.  The numbers below are those of a 0.15 m radius tank filled 0.3 m
  deep with water (h/a = 2); sloshsim.analog overwrites them from a BauerModel.

  What MJCF cannot express is added at run time by the passive-force callback
  (sloshsim/_passive.py, sloshsim/analog.py): the paraboloid constraint
  z = (C/2a)(x^2 + y^2) as an exact Lagrange multiplier, the radial spring
  k_s r^(2p-1) toward the axis, its linear correction m_s(w^2 - gC/a), the
  damping on the velocity relative to the paraboloid, and the prescribed tank
  motion y_T(t).  Loaded on its own (in MuJoCo's viewer, say) the mass rests at the
  paraboloid's vertex on the lower limit of its vertical joint; sloshsim removes
  that limit, which the exact constraint makes unnecessary.
-->
<mujoco model="sloshsim_tank">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.0005" integrator="RK4" gravity="0 0 -9.81"/>

  <!-- Scenery for viewing the file alone: a headlight bright enough for the translucent
       liquid, a sky, a floor and a light.  None of it is in the tank's subtree, so none
       of it is copied when sloshsim attaches the tank to a vehicle. -->
  <visual>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.5 0.5 0.5" specular="0.1 0.1 0.1"/>
  </visual>
  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="1 1 1" rgb2="0.75 0.8 0.9"
             width="64" height="64"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.85 0.85 0.85" rgb2="0.7 0.7 0.7"
             width="64" height="64"/>
    <material name="floor" texture="grid" texrepeat="10 10" reflectance="0"/>
  </asset>

  <worldbody>
    <light name="key" pos="-0.3 -0.3 1.5" dir="0.2 0.2 -1" directional="true" diffuse="0.5 0.5 0.5"/>
    <geom name="floor" type="plane" size="1 1 0.01" material="floor" contype="0" conaffinity="0"/>
    <!-- Tank frame: origin at the centre of the tank bottom, Z along the tank axis. -->
    <body name="tank" pos="0 0 0">
      <!-- Prescribed lateral motion y_T(t) along the excitation axis (removed when the
           tank rides on a vehicle). -->
      <joint name="tank_slide" type="slide" axis="0 1 0"/>
      <!-- The liquid at rest: a translucent cylinder of radius a and depth h, no collisions,
           no mass (the rigid part of the liquid is the next geom). -->
      <geom name="liquid" type="cylinder" size="0.15 0.15" pos="0 0 0.15" mass="0"
            contype="0" conaffinity="0" group="1" rgba="0.2 0.45 0.9 0.3"/>
      <!-- The nonsloshing mass m0 at its height h/2 + H0 (or the tank's own mass). -->
      <geom name="rigid_mass" type="sphere" size="0.012" pos="0 0 0.1505" mass="15.0"
            contype="0" conaffinity="0" group="2" rgba="0.2 0.2 0.3 1"/>
      <!-- Vertex of the paraboloid z = (C/2a) r^2: the slosh mass's rest point, at h/2 + H1. -->
      <site name="vertex" pos="0 0 0.1451" size="0.004" rgba="1 1 1 1"/>
      <!-- Rest point of the spring's inner end; the end slides frictionlessly along the
           tank axis, at the mass's height, so the spring stays horizontal. -->
      <site name="spring_anchor" pos="0 0 0.1451" size="0.003" rgba="0.9 0.6 0.1 1"/>
      <!-- The slosh mass m_s.  Its three slide joints are its displacement from the vertex
           in the tank frame: X = paper z (= a zeta), Y = paper y (= a eta), Z = the rise. -->
      <body name="slosh" pos="0 0 0.1451">
        <joint name="slosh_x" type="slide" axis="1 0 0"/>
        <joint name="slosh_y" type="slide" axis="0 1 0"/>
        <joint name="slosh_z" type="slide" axis="0 0 1" range="0 0.15"/>
        <geom name="slosh_mass" type="sphere" size="0.009" mass="8.69"
              contype="0" conaffinity="0" rgba="0.9 0.3 0.2 1"/>
        <!-- Frame of the force sensor: aligned with the tank (slide joints do not rotate). -->
        <site name="slosh_site" pos="0 0 0" size="0.002"/>
      </body>
    </body>
  </worldbody>

  <sensor>
    <!-- Interaction force between the slosh mass and the tank, tank frame. -->
    <force name="slosh_force" site="slosh_site"/>
  </sensor>
</mujoco>
