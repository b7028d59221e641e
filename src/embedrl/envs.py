"""embedrl for torchrl's users: the sonar env, and an observation transform that puts any
fitted embedding in front of an agent.

```python
from torchrl.envs import TransformedEnv
from embedrl.envs import EmbedReadings, SonarEnv
env = TransformedEnv(SonarEnv("one_obstacle", sensors=72, batch_size=[16]),
                     EmbedReadings.from_cache("isomap", sensors=72, dim=2))
td = env.rollout(100)          # td["embedded"] [100, 16, 2]: the paper's translation
```
"""

from __future__ import annotations

import torch
from torchrl.data import Bounded, Composite, Unbounded
from torchrl.envs.transforms import ObservationTransform

from embedrl.config import UserError, compose
from embedrl.embedding import Embedding
from embedrl.evolution.spec import RunSpec
from embedrl.sim import SonarEnv

__all__ = ["EmbedReadings", "SonarEnv"]


def embedding_is_bounded(embedding: Embedding) -> bool:
    """Whether the images of new readings stay in [0, 1]: with ``clip_alpha`` the
    translation cannot leave the training images' box, and identity is the readings."""
    return bool(getattr(embedding, "clip_alpha", False)) or \
        type(embedding).__name__ == "Identity"


class EmbedReadings(ObservationTransform):
    """Maps the observation ``in_key`` (readings / range, [..., D]) to its image under a
    fitted embedding, written to ``out_key`` ([..., dim]), with the embedding's own
    translation (the paper's line projection for Isomap, Kernel PCA and the plugins).

    Parameters
    ----------
    embedding : Embedding
        Fitted on readings of D sensors (``make_embedding(...).fit(...)``, or
        ``from_cache``).
    in_key, out_key : str
        The raw observation, and where its image goes (the raw one is kept).

    Notes
    -----
    The new spec is ``dim`` wide: bounded in [0, 1] when the translation cannot leave the
    training images' box (``clip_alpha``, or identity); otherwise unbounded, because the
    paper's rule extrapolates (``alpha`` is at most 1/2 but has no lower bound).  Works on
    any torchrl env whose ``in_key`` is a flat vector of D numbers.
    """

    def __init__(self, embedding: Embedding, in_key: str = "sonar", out_key: str = "embedded"):
        if not isinstance(embedding, Embedding) or getattr(embedding, "Y_", None) is None:
            raise UserError("EmbedReadings needs a fitted embedding: "
                             "make_embedding(name, dim=...).fit(readings), or "
                             "EmbedReadings.from_cache(name, sensors=..., dim=...)")
        super().__init__(in_keys=[in_key], out_keys=[out_key])
        self.embedding = embedding

    @classmethod
    def from_cache(cls, embedding: str = "isomap", sensors: int = 72, dim: int = 2,
                   overrides: list[str] | tuple = (), **kw) -> EmbedReadings:
        """The embedding of ``python -m embedrl embedding=... sensors=... dim=...`` (its
        collected readings and fit, from the cache like any run's): one call."""
        cfg = compose([f"embedding={embedding}", f"sensors={sensors}", f"dim={dim}",
                       *overrides])
        return cls(RunSpec.from_config(cfg, embedding).fitted_embedding()[0], **kw)

    @property
    def width(self) -> int:
        return int(self.embedding.X_.shape[1])

    def _apply_transform(self, readings: torch.Tensor) -> torch.Tensor:
        flat = readings.reshape(-1, readings.shape[-1])
        images = self.embedding.transform(flat)
        return images.to(readings.dtype).reshape(*readings.shape[:-1], images.shape[-1])

    def _reset(self, tensordict, tensordict_reset):
        return self._call(tensordict_reset)

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        """The env's spec with ``out_key``, ``dim`` wide, beside ``in_key`` (checked to be
        the fitted readings' width)."""
        in_key, out_key = self.in_keys[0], self.out_keys[0]
        spec = observation_spec[in_key]
        if spec.shape[-1] != self.width:
            raise UserError(f"EmbedReadings: observation {in_key!r} is {spec.shape[-1]} wide, "
                             f"but the embedding was fitted on {self.width} sensors")
        shape = (*spec.shape[:-1], self.embedding.dim)
        observation_spec[out_key] = (
            Bounded(0.0, 1.0, shape=shape, dtype=spec.dtype, device=spec.device)
            if embedding_is_bounded(self.embedding)
            else Unbounded(shape=shape, dtype=spec.dtype, device=spec.device))
        return observation_spec
