<!--
  Rider and bicycle (Randløv & Alstrøm 1998 balancing task) rolling on a plane through contact.

  Frame: x forward, y left, z up; the free-joint body `frame` has its origin at the rear
  contact point, so tilting it about its x axis rolls the bicycle about the contact line.
  Constants from Randløv & Alstrøm 1998 ("R&A") where they mean the same thing, the steering
  geometry and the fork from the Meijaard et al. 2007 benchmark ("MJ"). SI units, angles in
  degrees (declared below). Provenance table and MuJoCo version: models/README.md.
-->
<mujoco model="bicycle">
  <compiler angle="degree"/>
  <!-- dt 2 ms, 5 physics steps per 0.01 s control step (R&A's dt); dt 10 ms lost wheel
       contact at times (docs/facts.md). g = 9.82 m/s^2 as in R&A. -->
  <option timestep="0.002" integrator="implicitfast" gravity="0 0 -9.82"/>

  <default>
    <default class="visual">
      <geom contype="0" conaffinity="0" group="1" mass="0" density="0"/>
    </default>
    <default class="tyre">
      <!-- A thin ellipsoid of the tyre radius: one contact point with the plane. condim 3
           (no torsional friction), so steering about the contact is free as for a knife
           edge. -->
      <geom type="ellipsoid" size="0.34 0.015 0.34" condim="3" friction="1.2 0.005 0.0001"
            contype="1" conaffinity="0" rgba="0.1 0.1 0.1 1" mass="0"/>
    </default>
  </default>

  <worldbody>
    <light name="sun" pos="0 0 5" dir="0 0 -1" directional="true"/>
    <geom name="ground" type="plane" size="0 0 1" contype="0" conaffinity="1"
          rgba="0.55 0.6 0.55 1"/>
    <body name="frame" pos="0 0 0">
      <camera name="chase" mode="trackcom" pos="-3 -3 1.6" xyaxes="1 -1 0 0.3 0.3 1"/>
      <freejoint name="root"/>
      <!-- R&A: bicycle 15 kg; of it MJ's 4 kg front assembly is the fork below, 11 kg the
           rear frame. Bicycle + cyclist CM at R&A's h = 0.94 m with the cyclist 0.30 m
           above the bicycle's CM => bicycle CM 0.70 m, cyclist CM 1.00 m; both 0.66 m
           behind the front contact (R&A's c). The frame is a 1.1 m rod. -->
      <inertial pos="0.45 0 0.70" mass="11" diaginertia="0.2 1.1 1.1"/>
      <geom name="top_tube" class="visual" type="capsule" size="0.02"
            fromto="0 0 0.34 1.00 0 0.75" rgba="0.7 0.1 0.1 1"/>
      <geom name="seat_tube" class="visual" type="capsule" size="0.02"
            fromto="0.45 0 0.34 0.40 0 0.85" rgba="0.7 0.1 0.1 1"/>

      <body name="rear_wheel" pos="0 0 0.34">
        <joint name="rear_axle" type="hinge" axis="0 1 0"/>
        <!-- R&A tyre: 1.7 kg, r = 0.34 m; I about the axle M r^2 (R&A's I_dc), about a
             diameter M r^2 / 2 (R&A's I_dl). -->
        <inertial pos="0 0 0" mass="1.7" diaginertia="0.09826 0.19652 0.09826"/>
        <geom name="rear_tyre" class="tyre"/>
      </body>

      <!-- Steering: MJ's steer-axis tilt 18 deg (top backwards) and trail 0.08 m with R&A's
           wheel contacts 1.11 m apart and r = 0.34 m: the axis meets the ground at
           x = 1.19 m; the fork body sits on the axis at axle height (x = 1.0795 m), its z
           axis along the steer axis; fork offset 0.0305 m horizontally to the axle. -->
      <body name="fork" pos="1.0795 0 0.34" euler="0 -18 0">
        <!-- Handlebar limit +-80 deg as R&A. No steering damping (R&A has none). -->
        <joint name="steer" type="hinge" axis="0 0 1" limited="true" range="-80 80"
               armature="0.001"/>
        <!-- MJ front frame: 4 kg, CM 0.70 m high just ahead of the axis; inertia MJ's I_H
             with its small off-diagonal term dropped, in the steer frame. -->
        <inertial pos="0.0166 0 0.373" mass="4" diaginertia="0.059 0.06 0.007"/>
        <geom name="fork_blade" class="visual" type="capsule" size="0.015"
              fromto="0.029 0 -0.0094 0 0 0.55" rgba="0.7 0.1 0.1 1"/>
        <geom name="handlebar" class="visual" type="capsule" size="0.015"
              fromto="-0.05 -0.28 0.6 -0.05 0.28 0.6" rgba="0.2 0.2 0.2 1"/>
        <body name="front_wheel" pos="0.029 0 -0.0094">
          <joint name="front_axle" type="hinge" axis="0 1 0"/>
          <inertial pos="0 0 0" mass="1.7" diaginertia="0.09826 0.19652 0.09826"/>
          <geom name="front_tyre" class="tyre"/>
        </body>
      </body>

      <!-- R&A cyclist: 60 kg, CM 1.00 m high (see above), shifting sideways by d (R&A's
           displacement) on a slide joint; inertia of a 0.4 x 0.3 x 0.8 m box. -->
      <body name="rider" pos="0.45 0 1.00">
        <joint name="lean" type="slide" axis="0 1 0" limited="true" range="-0.2 0.2"/>
        <inertial pos="0 0 0" mass="60" diaginertia="4.0 3.65 1.25"/>
        <geom name="torso" class="visual" type="box" size="0.15 0.2 0.35"
              rgba="0.2 0.3 0.7 0.8"/>
        <geom name="head" class="visual" type="sphere" size="0.1" pos="0.05 0 0.5"
              rgba="0.9 0.75 0.6 1"/>
      </body>
    </body>
  </worldbody>

  <keyframe>
    <!-- The episode start: upright at the origin, heading +x, rolling at R&A's 10 km/h
         (frame 2.778 m/s, both wheels 8.170 rad/s); tasks/bicycle.py sets the same state
         (tests/test_bicycle_variant.py checks they agree). -->
    <key name="upright" qpos="0 0 0 1 0 0 0 0 0 0 0" qvel="2.777778 0 0 0 0 0 8.169935 0 8.169935 0"/>
  </keyframe>

  <actuator>
    <!-- R&A torque on the handlebar, T in {-2, 0, 2} N m. -->
    <motor name="steer" joint="steer" gear="1" ctrllimited="true" ctrlrange="-2 2"/>
    <!-- R&A displacement d of the cyclist (m): a stiff position servo on the slide. The
         range covers d = +-0.02 plus noise of +-0.02. -->
    <position name="lean" joint="lean" kp="3000" dampratio="1" ctrllimited="true"
              ctrlrange="-0.04 0.04"/>
    <!-- Rear-wheel velocity servo holding R&A's 10 km/h: ctrl = v / r = 8.17 rad/s. The
         range (up to 40 rad/s = 13.6 m/s) lets the task run at other speeds. -->
    <velocity name="drive" joint="rear_axle" kv="20" ctrllimited="true" ctrlrange="0 40"/>
  </actuator>
</mujoco>
