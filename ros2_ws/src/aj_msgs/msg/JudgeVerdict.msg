# What a judge did with one proposal (paper Algorithm 1). The actor uses it for its
# 0.5 * r update of the proposed action (Section III.A); recorders use it for interjections.
std_msgs/Header header  # stamp: sim time of the tick; frame_id: map

# Levels numbered as in OptionChoice (one numbering for every message), top down.
uint8 ROOT = 0
uint8 STRATEGIST = 1
uint8 TACTICIAN = 2
uint8 level         # hierarchy level the judge sits at [-]

uint64 tick         # command tick of the proposal [-]
uint32 episode      # episode index [-]
uint8 proposed      # action or option the actor proposed [-]
uint8 judged        # action or option passed on (the backup action when overruled) [-]
bool overruled      # judged != proposed because the judge replaced it [-]
bool enabled        # false: the judge is switched off and passed the proposal through [-]
float32 probability # overrule probability Pr_j(a = a_j | s) used for this proposal, in [lower bound, 1] [-]
string state_key    # state the probability belongs to [-]
uint32 interjections  # overrules so far in this episode, this one included [-]
