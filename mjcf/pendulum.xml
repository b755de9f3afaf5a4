<!--
  The spherical pendulum comparison model (sloshsim.pendulum) on a tank slide: a bob of mass
  m_s on a rod of length L = g / w_s^2, hinged on the tank's axis by a ball joint.

  Axes: MuJoCo is z-up, the excitation along Y.  The paper's (x, y, z) map to MuJoCo's
  (-Z, Y, X): eta is the bob's Y / a, zeta its X / a.

  The numbers below are those of a pendulum of L = 0.5 m, m_s = 1 kg, g = 9.81 m/s^2 with no
  damping; sloshsim.analog overwrites them (element by name) from a PendulumModel:

  * joint "tank": the tank's slide along Y, with armature TANK_MASS_RATIO * m_s, so that the
    bob's reaction hardly moves it, and a stiffness that makes it oscillate at the forcing
    frequency (how a harmonic tank motion reaches every RK4 stage with no callback);
  * body "bob" on the ball joint "swing" (damping 2 m_s w_s gamma L^2): a rigid body of mass
    m_s / (1 - eps) with its centre at (1 - eps) L below the hinge and isotropic inertia
    eps m_s L^2 (eps = BOB_INERTIA_RATIO = 0.1), whose rod moves exactly as the point mass's;
  * geoms "rod" and "bob" are drawings only (massless, no collisions).
-->
<mujoco model="spherical_pendulum">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="0.001" integrator="RK4" gravity="0 0 -9.81">
    <flag contact="disable" constraint="disable"/>
  </option>
  <worldbody>
    <body name="tank" pos="0 0 0">
      <joint name="tank" type="slide" axis="0 1 0" armature="1e10" stiffness="0" damping="0"/>
      <inertial pos="0 0 0" mass="1e-06" diaginertia="2.5e-08 2.5e-08 2.5e-08"/>
      <body name="bob" pos="0 0 0">
        <joint name="swing" type="ball" damping="0"/>
        <inertial pos="0 0 -0.45" mass="1.1111111111111112" diaginertia="0.025 0.025 0.025"/>
        <geom name="rod" type="capsule" fromto="0 0 0 0 0 -0.5" size="0.005" contype="0" conaffinity="0"/>
        <geom name="bob" type="sphere" pos="0 0 -0.5" size="0.025" contype="0" conaffinity="0"/>
      </body>
    </body>
  </worldbody>
</mujoco>
