<!--
  XY-table of WFW report 91.044, section 4.1 and appendix C: the FLEXIBLE table (torsion spring
  between belt wheels 1 and 2). Robot only; scene.xml adds floor, light and camera.

  Kinematic tree (one tree, so that tendon armature is exact; engine notes M6):
    world -> x_slide_2   slide  "x2"    along world x  [m]   (x-slide 2 on slideway 2, y = 0)
          -> y_slideway  hinge  "alpha" about -z       [rad] (tilt; alpha > 0 when slide 1 leads)
          -> end_effector slide "y"     along the bar  [m]   (measured from x-slide 2, as in C.1)
  Wheel angles of appendix C as fixed tendons (linear in qpos, exact within the tree):
    phi1 = (x2 + b*alpha)/r_x,  phi2 = x2/r_x,  phi3 = y/r_y,  torsion_spring = phi1 - phi2.
  x-slide 1 (m1) moves along x only; its kinetic energy 1/2 m1 r_x^2 phi1'^2 is carried exactly
  by the armature of tendon phi1 (with J1). It is drawn on the y-slideway at distance b.
  The engine's alpha is the small-angle alpha = (x1 - x2)/b of appendix C (x1 = x2 + b*alpha
  instead of x2 + b*tan(alpha): O(b alpha^3/3), 3 um at alpha = 0.02 rad).

  Units: SI (m, kg, s, rad, N, N m). Every value comes from bench/plants/xy_table_params.py
  (XYTableParams), where each choice is justified; the lumped values of eqs. 4.1-4.2 are met
  exactly: theta1 = J1 + (m1+m2+me+my) rx^2 = 2.34e-3 kg m^2, theta2 = J3 + me ry^2 = 2.80e-4
  kg m^2, W1 + W2 = 0.40 N m, W3 = 0.02 N m.
    r_x = sqrt(2.34e-3/46.5) = 7.093841036079205e-3 m  (theta1/r_x^2 = 46.5 kg, section 5.1)
    r_y = sqrt(2.80e-4/4.3)  = 8.06946584785929e-3 m   (theta2/r_y^2 = 4.3 kg, section 5.1)
    b = l = 1.2 m; m1 = m2 = 5 kg; m_y = 30 kg; m_e = 2 kg; J1 = 4.5 kg * r_x^2; J2 = 0;
    J3 = 2.3 kg * r_y^2; W1 = W2 = 0.20 N m; W3 = 0.02 N m; k = 0.30 N m/rad.

  Gravity: left on (MuJoCo default). The table is horizontal: both slides are horizontal and the
  hinge axis is vertical, so gravity does no work on any joint and never enters the joint
  dynamics (qfrc_bias at rest is 0; tests/test_xy_table_model.py checks it).
-->
<mujoco model="xy_table">
  <compiler angle="radian" autolimits="true"/>

  <!-- timestep 1 ms (chosen; friction-loss time constant 2*timestep, engine notes M3);
       implicitfast: menagerie's recommended integrator (the model has no damping, so it equals
       Euler here) -->
  <option timestep="0.001" integrator="implicitfast"/>

  <default>
    <default class="xy_table">
      <!-- no joint damping or armature: appendix C has none (inertias sit on the tendons) -->
      <joint damping="0" armature="0" frictionloss="0"/>
      <!-- Coulomb friction as friction loss, tuned to track sign() (engine notes M3):
           time constant 2*timestep = 0.002 s (smaller is clamped), damping ratio 1 -->
      <tendon solreffriction="0.002 1" solimpfriction="0.99 0.999 0.001" width="0.003"/>
      <!-- ctrl is the wheel torque [N m]; the report gives no torque limit -->
      <motor ctrllimited="false" gear="1"/>
      <!-- all geoms are visual only: the planar dynamics have no contacts; masses come from
           explicit <inertial> elements -->
      <geom contype="0" conaffinity="0" group="2" density="0"/>
      <site group="3"/>
      <default class="rail">
        <geom type="box" material="rail"/>
      </default>
      <default class="carriage">
        <geom type="box" material="carriage"/>
      </default>
      <default class="drive">
        <geom type="cylinder" material="drive"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="base" rgba="0.35 0.35 0.38 1"/>
    <material name="rail" rgba="0.75 0.75 0.78 1"/>
    <material name="carriage" rgba="0.15 0.35 0.65 1"/>
    <material name="beam" rgba="0.85 0.55 0.15 1"/>
    <material name="effector" rgba="0.8 0.1 0.1 1"/>
    <material name="drive" rgba="0.1 0.1 0.1 1"/>
    <!-- the torsion shaft: dark rubber grey, not the green of the videos' desired path -->
    <material name="spring" rgba="0.16 0.16 0.17 1"/>
  </asset>

  <worldbody>
    <!-- fixed frame: base plate, slideway 2 at y = 0, slideway 1 at y = b = 1.2 m; rails span
         the x range of the slides [0, 1.3] m plus the carriage half-length -->
    <geom name="base_plate" class="xy_table" type="box" pos="0.65 0.6 0.01" size="0.85 0.75 0.01"
      material="base"/>
    <geom name="slideway_2" class="rail" pos="0.65 0 0.035" size="0.75 0.03 0.015"/>
    <geom name="slideway_1" class="rail" pos="0.65 1.2 0.035" size="0.75 0.03 0.015"/>
    <!-- belt wheels 1 and 2 at the x = -0.15 m end, joined by the torsion shaft (spring k);
         motor 1 drives wheel 1 -->
    <geom name="wheel_1" class="drive" pos="-0.15 1.2 0.06" size="0.03 0.02"/>
    <geom name="wheel_2" class="drive" pos="-0.15 0 0.06" size="0.03 0.02"/>
    <geom name="motor_1" class="drive" pos="-0.15 1.3 0.06" size="0.04 0.06" zaxis="0 1 0"/>
    <geom name="torsion_shaft" class="xy_table" type="capsule" fromto="-0.15 0 0.06 -0.15 1.2 0.06"
      size="0.008" material="spring"/>

    <body name="x_slide_2" childclass="xy_table" pos="0.5 0 0.07">
      <!-- slide 2 position x2 = r_x phi2 [m]; pos = ref = 0.5 so that qpos is the world x and
           the reset pose is the path centre of section 4.2; range: slideway length -->
      <joint name="x2" type="slide" axis="1 0 0" ref="0.5" range="0 1.3"/>
      <!-- m2 = 5 kg (XYTableParams.m2, a carriage); it only translates, so its rotational
           inertia (0.2 x 0.12 x 0.04 m block) never enters the dynamics -->
      <inertial pos="0 0 0" mass="5" diaginertia="0.0067 0.0173 0.0227"/>
      <geom name="x_slide_2" class="carriage" size="0.1 0.06 0.02"/>

      <body name="y_slideway" pos="0 0 0.04">
        <!-- tilt alpha = r_x (phi1 - phi2)/b [rad] about the vertical axis at x-slide 2's
             pivot; axis -z so that alpha > 0 turns the beam towards +x (x1 > x2);
             range +-0.1 rad: a mechanical stop far outside the +-0.03 rad the paths need -->
        <joint name="alpha" type="hinge" axis="0 0 -1" range="-0.1 0.1"/>
        <!-- m_y = 30 kg (beam with guide, belt and motor 3), a uniform line of length
             l = 1.2 m from x-slide 2 (appendix C: point masses; C.1's (1/3) m_y (l/b)^2 is the
             line's inertia about its end): centre at l/2 = 0.6 m, Izz = m_y l^2/12 = 3.6 kg m^2;
             Ixx likewise; Iyy = 0.05 (cross-section, never excited) -->
        <inertial pos="0 0.6 0" mass="30" diaginertia="3.6 0.05 3.6"/>
        <geom name="y_slideway" class="xy_table" type="box" pos="0 0.6 0" size="0.03 0.62 0.02"
          material="beam"/>
        <!-- x-slide 1 drawn where the beam crosses slideway 1 (distance b = 1.2 m); massless
             here, its mass m1 is carried by tendon phi1 (see the tendon section) -->
        <geom name="x_slide_1" class="carriage" pos="0 1.2 -0.04" size="0.1 0.06 0.02"/>
        <geom name="motor_3" class="drive" pos="0 -0.12 0" size="0.035 0.05" zaxis="0 1 0"/>

        <body name="end_effector" pos="0 0.5 0.04">
          <!-- end-effector position y = r_y phi3 along the beam, from x-slide 2 [m]; ref 0.5:
               reset pose at the path centre; range: the beam l = 1.2 m less the carriage -->
          <joint name="y" type="slide" axis="0 1 0" ref="0.5" range="0.05 1.15"/>
          <!-- m_e = 2 kg (XYTableParams.m_e), a point mass as in appendix C: the inertia is
               1e-12 kg m^2 only because MuJoCo needs a positive one (effect < 1e-16 kg m^2 on
               the wheel-angle mass matrix) -->
          <inertial pos="0 0 0" mass="2" diaginertia="1e-12 1e-12 1e-12"/>
          <geom name="end_effector" class="xy_table" type="box" size="0.05 0.05 0.02"
            material="effector"/>
          <site name="ee" pos="0 0 0" size="0.01"/>
        </body>
      </body>
    </body>
  </worldbody>

  <tendon>
    <!-- wheel angle phi1 = (x2 + b alpha)/r_x [rad]: coef 1/r_x = 140.96735392208677 1/m and
         b/r_x = 169.16082470650412 (b = 1.2 m).
         armature J1 + m1 r_x^2 = 4.5 r_x^2 + 5 r_x^2 = 4.7806451612903225e-4 kg m^2 (wheel 1
         with motor, plus x-slide 1 of mass m1 = 5 kg, whose x1 = r_x phi1);
         frictionloss W1 = 0.20 N m (theta3/2: two identical slideways) -->
    <fixed name="phi1" class="xy_table" armature="4.7806451612903225e-4" frictionloss="0.2">
      <joint joint="x2" coef="140.96735392208677"/>
      <joint joint="alpha" coef="169.16082470650412"/>
    </fixed>
    <!-- wheel angle phi2 = x2/r_x [rad]; armature J2 = 0 (appendix C); frictionloss
         W2 = 0.20 N m (theta3/2) -->
    <fixed name="phi2" class="xy_table" frictionloss="0.2">
      <joint joint="x2" coef="140.96735392208677"/>
    </fixed>
    <!-- wheel angle phi3 = y/r_y [rad]: coef 1/r_y = 123.92393980641052 1/m;
         armature J3 = 2.3 kg r_y^2 = 1.497674418604651e-4 kg m^2 (theta2 - m_e r_y^2);
         frictionloss W3 = theta4 = 0.02 N m -->
    <fixed name="phi3" class="xy_table" armature="1.497674418604651e-4" frictionloss="0.02">
      <joint joint="y" coef="123.92393980641052"/>
    </fixed>
    <!-- torsion spring between wheels 1 and 2: length phi1 - phi2 = (b/r_x) alpha, stiffness
         k = 0.30 N m/rad (open-loop flexible mode 4.9-5.0 Hz, a few Hz above the 10 rad/s
         bandwidth of section 4.2; XYTableParams.k); force exactly k (phi1 - phi2) -->
    <fixed name="torsion_spring" class="xy_table" stiffness="0.3" springlength="0">
      <joint joint="alpha" coef="169.16082470650412"/>
    </fixed>
  </tendon>

  <actuator>
    <!-- motor torques of section 4.1: ctrl = T1 on wheel 1, T3 on wheel 3 [N m] -->
    <motor name="T1" class="xy_table" tendon="phi1"/>
    <motor name="T3" class="xy_table" tendon="phi3"/>
  </actuator>

  <sensor>
    <!-- motor (wheel) angles and speeds [rad, rad/s] and the end-effector position [m] -->
    <tendonpos name="phi1_pos" tendon="phi1"/>
    <tendonpos name="phi2_pos" tendon="phi2"/>
    <tendonpos name="phi3_pos" tendon="phi3"/>
    <tendonvel name="phi1_vel" tendon="phi1"/>
    <tendonvel name="phi2_vel" tendon="phi2"/>
    <tendonvel name="phi3_vel" tendon="phi3"/>
    <framepos name="ee_pos" objtype="site" objname="ee"/>
  </sensor>

  <keyframe>
    <!-- path centre of section 4.2 (x = y = 0.5 m), spring relaxed -->
    <key name="home" qpos="0.5 0 0.5"/>
    <!-- path centre of section 5.4 (x = y = 0.8 m) -->
    <key name="centre_ch5" qpos="0.8 0 0.8"/>
  </keyframe>
</mujoco>
