# Summary of one finished episode, published by the env when an episode ends.
# Interjections are counted by the judges (JudgeVerdict), not here.
std_msgs/Header header  # stamp: sim time at the end of the episode; frame_id: map

uint32 episode             # episode index, from 0 [-]
uint64 steps               # primitive actions (command intervals) in the episode [-]
float64 episode_return     # sum of primitive rewards (paper Section V.C) [-]
uint32 collisions          # bounces in the episode [-]
uint32 fast_collisions     # bounces with impact speed >= v_safe [-]
float32 v_safe             # threshold used for fast_collisions (2.5 in the paper) [m/s]
uint32 battery_depletions  # times the battery reached its lower bound [-]
bool reached_goal          # true: goal reached; false: step cap [-]
float64 sim_time           # sim time the episode lasted [s]
