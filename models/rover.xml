<!-- rover-bench's rover: a K-Rex-like four-wheel-drive, all-wheel-steering rover with a LiDAR mast.

  Units: metres, kilograms, seconds, RADIANS (this file sets <compiler angle="radian">, and the
  compiler setting is global: a scene that includes this file must give its angles in radians
  or as quaternions). MuJoCo 2.2.2 has autolimits="false", so every range says limited="true".

  Frames: the root body `rover` (free joint `rover_root`) has x forward, y left, z up, its origin
  at the centre of the four wheel axles; at rest on flat ground the origin is one wheel radius
  (0.35 m) above the ground. Placed as below, it stands on a z = 0 floor.

  Key numbers: wheelbase 1.2 m (wheels at x = +-0.6), track 1.4 m (y = +-0.7), wheels of radius
  0.35 m and width 0.25 m (overall 2.0 m x 1.65 m), ground clearance 0.40 m under the chassis
  box, LiDAR site `lidar` 2.0 m above the ground and 0.4 m ahead of the origin (x forward,
  z up), total mass 431 kg.

  Suspension: each wheel module slides vertically on a spring-damper (`susp_XX`, +-0.1 m,
  15 kN/m, 1.2 kN s/m, preloaded so that it rests near 0); steering: a hinge about the vertical
  axis through the wheel centre (`steer_XX`, +-45 deg); drive: the wheel's spin hinge
  (`spin_XX`, positive = rolling forward).

  Actuators (XX = fl, fr, rl, rr):
    drive_XX  velocity servo on spin_XX, gear 0.35 (the wheel radius), so ctrl and the actuator
              force are the rim's linear speed (m/s, |ctrl| <= 3) and the rim's tractive force
              (N, |force| <= 1200): force = 3000 N/(m/s) * (ctrl - rim speed).
    steer_XX  position servo on steer_XX: ctrl = steering angle (rad, |ctrl| <= pi/4, positive
              turns the wheel's heading to the left), kp 2000 N m/rad, |torque| <= 600 N m.

  Collision: rover geoms have contype 2 / conaffinity 1, so they touch the world (MuJoCo's
  default 1 / 1) but never each other. Geom groups: 2 the chassis, mast and LiDAR head (these
  collide) and the suspension and steering housings (visual only: contype 0), 3 the wheels
  (wheel_fl, wheel_fr, wheel_rl, wheel_rr). The rover uses no other group, so a ray caster
  with groups 2 and 3 off does not see it; keep world geoms out of groups 2 and 3.

  Size: a wheel on a heightfield can make up to 50 contacts in MuJoCo 2.2.2 and the defaults
  (nconmax 100) overflow at once; 300 contacts (4 wheels + the chassis on a heightfield, and
  rocks) with 4 rows each (pyramidal cones, condim 3) and joint limits fit in njmax 1500.
  nstack: MuJoCo's default grows as 5 njmax^2 (92 MB per mjData); the rover on a 1601 x 1601
  heightfield with 200 contacts peaked at 50 kB, so 1e6 numbers (8 MB) leave a wide margin.

  Solver (measured for issue 9 with rover_ray_bench, benchmark BM_PhysicsOption: the rover
  driving 12 s at 2 m/s on marscape over the 0.15 m bumps, 3 interleaved repetitions; steps/s
  of CPU on this 2-core machine, contact field 0.1 m | 0.15 m):
    this option line (Newton, 1e-10, 50 its, pyramidal, dense)  6,100-6,500 | 9,000-9,800
    tolerance 1e-8 (MuJoCo's default) / 1e-6                    same        | same
    iterations 10 / 5                                           same        | same
    solver CG / PGS                                             4,500 / 2,300 | 6,600 / 3,900
    cone elliptic                                               4,800       | 8,600
    jacobian sparse (auto is dense: nv = 18 < 60)               4,500       | 8,500
  Newton converges in 2.5-2.8 iterations per step, so the tolerance and the iteration cap
  hardly ever bind: at 1e-8 this drive is the same to the last digit, 12 of 18 reference runs
  (seeds 1-3) end identically, the others differ a little, and one CI run (gap in rock wall,
  roughness) flips from goal to timeout, at no measurable speed. The solver is a quarter of a step; collision
  (libccd's MPR on every heightfield prism under a wheel) is about 60 %, and that scales with
  the contact field (scenario key terrain.physics_resolution, 0.1 m by default; FORMAT.md).
  So these settings stay as they are.

  Contacts: in MuJoCo 2.2.2 a wheel (cylinder) on a heightfield gets one contact per triangle
  prism it penetrates, at most mjMAXCONPAIR = 50 per geom pair (compiled in; no setting limits
  it further, and mjcb_contactfilter filters pairs, not contacts). Over the marscape drive the
  four wheels make 38 contacts per step on average (89 at most) on a 0.05 m field, 23 (56) on
  0.1 m, 16 (34) on 0.15 m and 14 (40) on 0.2 m.

  Open it with `mujoco-simulate rover_on_floor.xml` (this file has no ground).
-->
<mujoco model="rover">
  <compiler angle="radian"/>
  <option timestep="0.002" integrator="Euler" solver="Newton" iterations="50" tolerance="1e-10"/>
  <size nconmax="300" njmax="1500" nstack="1000000"/>

  <default>
    <default class="rover">
      <geom contype="2" conaffinity="1" condim="3" friction="1 0.005 0.0001" group="2"
            rgba="0.75 0.75 0.72 1"/>
      <default class="rover_visual">
        <geom contype="0" conaffinity="0" rgba="0.35 0.37 0.4 1"/>
      </default>
      <default class="rover_wheel">
        <geom type="cylinder" size="0.35 0.125" zaxis="0 1 0" mass="20" group="3"
              rgba="0.12 0.12 0.12 1"/>
      </default>
      <default class="rover_susp">
        <joint type="slide" axis="0 0 1" limited="true" range="-0.1 0.1" stiffness="15000"
               springref="-0.05" damping="1200"/>
      </default>
      <default class="rover_steer">
        <joint type="hinge" axis="0 0 1" limited="true" range="-0.785398163 0.785398163"
               damping="150" armature="0.5"/>
      </default>
      <default class="rover_spin">
        <!-- armature: the drive train's inertia seen at the wheel (keeps the velocity servo
             well inside the explicit integrator's stability limit when a wheel is airborne) -->
        <joint type="hinge" axis="0 1 0" damping="1" armature="2"/>
      </default>
      <default class="rover_drive">
        <velocity kv="3000" gear="0.35" ctrllimited="true" ctrlrange="-3 3" forcelimited="true"
                  forcerange="-1200 1200"/>
      </default>
      <default class="rover_steer_servo">
        <position kp="2000" ctrllimited="true" ctrlrange="-0.785398163 0.785398163"
                  forcelimited="true" forcerange="-600 600"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="rover" pos="0 0 0.36" childclass="rover">
      <freejoint name="rover_root"/>
      <!-- chassis box: 2.0 x 0.72 x 0.3 m, bottom 0.40 m above the ground at rest -->
      <geom name="chassis" type="box" size="1.0 0.36 0.15" pos="0 0 0.2" mass="300"/>
      <geom name="mast" type="cylinder" size="0.04 0.614" pos="0.4 0 0.964" mass="6"/>
      <geom name="lidar_head" type="cylinder" size="0.0425 0.072" pos="0.4 0 1.65" mass="1"
            rgba="0.2 0.2 0.22 1"/>
      <site name="lidar" pos="0.4 0 1.65" size="0.02" group="1"/>

      <body name="module_fl" pos="0.6 0.7 0">
        <joint name="susp_fl" class="rover_susp"/>
        <geom class="rover_visual" type="box" size="0.06 0.2 0.04" pos="0 -0.2 0.55" mass="6"/>
        <body name="steer_fl">
          <joint name="steer_fl" class="rover_steer"/>
          <geom class="rover_visual" type="cylinder" size="0.06 0.05" pos="0 0 0.45" mass="5"/>
          <body name="wheel_fl">
            <joint name="spin_fl" class="rover_spin"/>
            <geom name="wheel_fl" class="rover_wheel"/>
          </body>
        </body>
      </body>
      <body name="module_fr" pos="0.6 -0.7 0">
        <joint name="susp_fr" class="rover_susp"/>
        <geom class="rover_visual" type="box" size="0.06 0.2 0.04" pos="0 0.2 0.55" mass="6"/>
        <body name="steer_fr">
          <joint name="steer_fr" class="rover_steer"/>
          <geom class="rover_visual" type="cylinder" size="0.06 0.05" pos="0 0 0.45" mass="5"/>
          <body name="wheel_fr">
            <joint name="spin_fr" class="rover_spin"/>
            <geom name="wheel_fr" class="rover_wheel"/>
          </body>
        </body>
      </body>
      <body name="module_rl" pos="-0.6 0.7 0">
        <joint name="susp_rl" class="rover_susp"/>
        <geom class="rover_visual" type="box" size="0.06 0.2 0.04" pos="0 -0.2 0.55" mass="6"/>
        <body name="steer_rl">
          <joint name="steer_rl" class="rover_steer"/>
          <geom class="rover_visual" type="cylinder" size="0.06 0.05" pos="0 0 0.45" mass="5"/>
          <body name="wheel_rl">
            <joint name="spin_rl" class="rover_spin"/>
            <geom name="wheel_rl" class="rover_wheel"/>
          </body>
        </body>
      </body>
      <body name="module_rr" pos="-0.6 -0.7 0">
        <joint name="susp_rr" class="rover_susp"/>
        <geom class="rover_visual" type="box" size="0.06 0.2 0.04" pos="0 0.2 0.55" mass="6"/>
        <body name="steer_rr">
          <joint name="steer_rr" class="rover_steer"/>
          <geom class="rover_visual" type="cylinder" size="0.06 0.05" pos="0 0 0.45" mass="5"/>
          <body name="wheel_rr">
            <joint name="spin_rr" class="rover_spin"/>
            <geom name="wheel_rr" class="rover_wheel"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <velocity name="drive_fl" joint="spin_fl" class="rover_drive"/>
    <velocity name="drive_fr" joint="spin_fr" class="rover_drive"/>
    <velocity name="drive_rl" joint="spin_rl" class="rover_drive"/>
    <velocity name="drive_rr" joint="spin_rr" class="rover_drive"/>
    <position name="steer_fl" joint="steer_fl" class="rover_steer_servo"/>
    <position name="steer_fr" joint="steer_fr" class="rover_steer_servo"/>
    <position name="steer_rl" joint="steer_rl" class="rover_steer_servo"/>
    <position name="steer_rr" joint="steer_rr" class="rover_steer_servo"/>
  </actuator>
</mujoco>
