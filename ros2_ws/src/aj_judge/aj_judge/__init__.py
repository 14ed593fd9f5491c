"""The actor-judge safety filter (Algorithm 1, Eq. 4) as a library and as a node for any level."""
