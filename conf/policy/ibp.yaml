# Instance-Based Policy (paper III): I instances of (state in embedded space, action).
n_instances: 5
