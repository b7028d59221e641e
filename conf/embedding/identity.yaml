# IBP.j: no reduction; the policy sees the scaled readings themselves (dim = sensors).
_target_: embedrl.embedding.identity.Identity
dim: ${sensors}
