# aj tune judge: the best of 8 tactician judge settings by how close their interjections per primitive action
# come to Table 3's, rows 1-8, 150 episodes, seeds 1-5 (s0003, score -0.461); a --judge-config file of preset shrl
tactician: {backup: brake, state: ranges_velocity, unsafe_after_backup: punish, unsafe_speed: 2.5}
