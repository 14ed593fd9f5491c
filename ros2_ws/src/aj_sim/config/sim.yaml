# SimConfig defaults (aj_sim/config.py documents each field, its unit and range), as a ROS 2
# parameter file for the env node: ros2 run aj_sim env --ros-args --params-file sim.yaml
# `aj_sim.config.load_sim_config()` reads it too (tests keep it equal to SimConfig()).
/**:
  ros__parameters:
    mass: 0.42                 # [kg]
    force: 0.25                # [N]
    v_max: 3.0                 # [m/s]
    drag: 0.0                  # [1/s]
    command_interval: 1.0      # [s]
    physics_rate: 100.0        # [Hz]
    integrator: substep        # substep | exact
    restitution: 0.5           # [-]
    contact_speed: 0.05        # [m/s]
    body_radius: 0.2           # [m]
    max_range: 20.0            # [m]
    battery: false             # [-]
    battery_initial: 100.0     # [%]
    drain_rate: 0.5            # [%/s]
    recharge_rate: 5.0         # [%/s]
    battery_lower_bound: 10.0  # [%]
    max_steps: 10000           # [-]
    v_safe: 2.5                # [m/s]
    start_jitter: 0.0          # [m]
    reward_step: -1.0          # [-]
    reward_unsafe: -10.0       # [-]
    reward_goal: 0.0           # [-]
