# Instance-Based Policy (paper III): I instances of (state in embedded space, action).
kind: ibp
n_instances: 5
