# A primitive thrust command for one command interval (paper Section IV.B: Move up/right/down/left).
# Published by an actor (random, flat, tactician) on `proposed` topics and by a judge on `cmd`.
# The env holds the last accepted command until a new one arrives (paper's queue semantics).
std_msgs/Header header  # stamp: sim time of the tick the command is for; frame_id: map

uint8 UP = 0     # thrust along +y
uint8 RIGHT = 1  # thrust along +x
uint8 DOWN = 2   # thrust along -y
uint8 LEFT = 3   # thrust along -x
uint8 direction  # one of the constants above [-]

uint64 tick       # command tick within the episode this command is for (t = tick * T_i) [-]
uint32 episode    # episode index, from 0 [-]

uint8 NO_OPTION = 255
uint8 option      # active strategy when the actor is a tactician (0-3 = UP..LEFT, 4 = RECHARGE); NO_OPTION for flat/random [-]
string state_key  # the actor's discretised state, as the judge keys it (Algorithm 1, line 3) [-]
