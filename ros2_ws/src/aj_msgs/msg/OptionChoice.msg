# A temporally extended choice of the root or the strategist (HAM levels, paper Fig. 5 and 9),
# or the end of one. Choices go on `root/proposed` -> `root_option` and `strategist/proposed` ->
# `strategy`; ends go on `strategist/status` and `tactician/status`.
std_msgs/Header header  # stamp: sim time of the tick; frame_id: map

uint8 ROOT = 0
uint8 STRATEGIST = 1
uint8 TACTICIAN = 2
uint8 level       # who made the choice, or whose machine ended [-]

# Root options
uint8 EXPLORE = 0
uint8 RECHARGE_OPTION = 1
# Strategist options (strategies): UP = 0, RIGHT = 1, DOWN = 2, LEFT = 3 as in PrimitiveCommand,
uint8 RECHARGE = 4  # the fixed recharge policy, run when the root chose RECHARGE_OPTION
uint8 NONE = 255
uint8 option      # the chosen (or ended) option, one of the constants above [-]

uint64 tick       # command tick the choice is for, or at which the option ended [-]
uint32 episode    # episode index [-]
string state_key  # the chooser's discretised state (what a judge at this level keys on) [-]
float64 value     # the chooser's greedy value of its state (strategist choices); NaN: not given [-]

bool terminated   # false: a new choice; true: the option named above has ended [-]
uint8 REASON_NONE = 0
uint8 REASON_SUBGOAL = 1    # strategy: stationary near a wall in its direction; recharge: battery full
uint8 REASON_STEP_CAP = 2   # the option ran for its maximum number of ticks
uint8 REASON_EPISODE_END = 3
uint8 REASON_HANDBACK = 4   # strategist ran its maximum number of strategies and returns to the root
uint8 reason      # why the option ended (terminated only) [-]
uint32 duration   # ticks the option ran (terminated only) [-]
float64 discounted_reward  # sum of gamma^i * r_i over the option (terminated only) [-]
