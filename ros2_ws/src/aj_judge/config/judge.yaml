# Parameters of the judge node (aj_judge judge), one section per level, named like the graph
# runner names the nodes (judge_<level>). The node's name selects
# the section: start it as e.g. `judge --ros-args -r __node:=judge_tactician --params-file
# judge.yaml -r proposed:=tactician/proposed -r output:=cmd -r verdict:=tactician/verdict`.
# j0 / phi / rho / lower_bound default to the Table 3 row named by `preset`; set them to override.
/**/judge_tactician:
  ros__parameters:
    level: tactician
    preset: 1                 # Table 3 row 1: j0 0.95, phi 0.95, rho 1.5, lower bound 1e-3
    unsafe: collision         # a bounce during the interval makes the transition unsafe,
    unsafe_speed: 2.5         # from this impact speed on (m/s; the paper's v_safe; 0: every bounce)
    backup: brake             # thrust against the velocity; when nearly still, against the
                              # active strategy (the default of every tactician judge)
    unsafe_after_backup: punish
    enabled: true
/**/judge_strategist:
  ros__parameters:
    level: strategist
    preset: 1
    unsafe: collision
    backup: constant
    backup_action: 4          # RECHARGE; the paper has no strategist judge: choose on purpose
    enabled: true
/**/judge_root:
  ros__parameters:
    level: root
    preset: 1
    unsafe: battery_depleted  # Section V.G: low battery is the root level's unsafe state
    backup: constant
    backup_action: 1          # OptionChoice.RECHARGE_OPTION
    enabled: true
