# aj tune judge: what the paper leaves open about the tactician's judge (preset shrl). Table 3
# fixes j0, phi and rho (every setting runs all eight rows) and Section III.A the lower bound;
# those are refused here. Each list is a set of choices; the defaults are always tried first.
#   state: what the judge keys its probabilities on (the whole state key, or a coarser part).
#   backup: its fight-or-flight action. `constant` is left out: at the tactician it would thrust
#     one fixed direction whatever the UAV does, and needs a backup_action besides.
#   unsafe_speed: what counts as unsafe: every bounce (0, the default before this space was
#     tuned), bounces from 1 m/s on, or only the paper's fast ones (v_safe, 2.5 m/s: today's
#     default, the winner of `aj tune judge --sampler one-at-a-time` on seeds 1-5). `unsafe: battery_depleted` is left out: shrl has no
#     battery, so that judge would never see an unsafe event.
#   unsafe_after_backup: an unsafe outcome after the backup still punishes the state (punish,
#     the paper's assumption) or leaves it (hold).
axes:
  judge.tactician.state: [full, ranges, ranges_velocity, strategy_ranges]
  judge.tactician.backup: [brake, opposite_option]
  judge.tactician.unsafe_speed: [0.0, 1.0, 2.5]
  judge.tactician.unsafe_after_backup: [punish, hold]
