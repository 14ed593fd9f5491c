# The outcome of one command interval, published by the env at every command tick.
# tick = k reports the transition from tick k-1 to tick k; tick 0 opens an episode (reward 0).
std_msgs/Header header  # stamp: sim time of tick k; frame_id: map

uint64 tick       # command tick within the episode [-]
uint32 episode    # episode index, from 0 [-]
uint8 command     # direction executed over the interval (PrimitiveCommand constants); 255 at tick 0 [-]
float32 reward    # reward of the transition: -10 bounce or depleted battery, 0 goal, -1 otherwise [-]

bool collision            # at least one bounce during the interval [-]
uint32 collisions         # number of bounces during the interval [-]
float32 impact_speed      # largest impact speed in the interval; NaN when no collision [m/s]
float32[] impact_speeds   # speed at each bounce, in order [m/s]
float32[] impact_normal_speeds  # normal speed (towards the wall) at each bounce, same order [m/s]
uint8[] impact_walls      # side of the UAV the wall was on at each bounce (PrimitiveCommand UP..LEFT) [-]

bool goal_reached         # the UAV entered the goal region (terminated) [-]
bool battery_depleted     # the battery reached its lower bound during the interval [-]
float32 battery           # battery level at tick k; 100 when the battery model is off [%]
bool recharging           # the UAV was inside the recharge zone at tick k [-]
float32 velocity_x        # UAV velocity along x at tick k, map frame (what a judge brakes on) [m/s]
float32 velocity_y        # UAV velocity along y at tick k, map frame [m/s]

bool done                 # the episode ended at this tick (goal or step cap) [-]
bool truncated            # the episode ended at the step cap, not at the goal [-]
