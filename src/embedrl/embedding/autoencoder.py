"""An MLP autoencoder over the readings, trained in torch: the embedding a deep-learning
user reaches for first.

The encoder maps D readings through ``hidden`` widths to ``dim`` numbers; the decoder
mirrors it back to D, with a sigmoid at the end because readings lie in [0, 1].  It is
trained to reconstruct the n_d chosen readings (mean squared error, AdamW), and the
encoder's outputs on them are the training images.  Out of sample, ``projection=line`` is
the paper's translation over those images (so the fast loop serves it) and
``projection=native`` is the encoder itself, a batched torch module on the readings'
device (the reference loop, CPU or CUDA).

Repeatable: the weights' initialisation and the batches' order come from ``seed`` alone
(the global torch generator is left as it was), and on CPU training runs on one thread,
because a matrix product summed over another number of threads rounds differently.  The
same parameters and readings give the same bytes of the fit on CPU; a CUDA fit
(``device: cuda``) is keyed apart in the cache and not promised bit for bit.
"""

from __future__ import annotations

import contextlib
import copy
import logging
import math
import time

import numpy as np
import torch
from torch import nn
from tqdm import tqdm

from embedrl.config import UserError
from embedrl.embedding.base import Embedding, _as_numpy, is_integer

ACTIVATIONS = {"tanh": nn.Tanh, "relu": nn.ReLU, "elu": nn.ELU}
log = logging.getLogger("embedrl")


class Autoencoder(Embedding):
    """MLP autoencoder to ``dim`` dimensions.

    Parameters
    ----------
    hidden : list of int
        Widths of the encoder's hidden layers, input side first (the decoder mirrors them).
    activation : {"tanh", "relu", "elu"}
    epochs : int
        Passes over the training readings.
    lr : float
        AdamW's learning rate.
    batch_size : int
        Readings per step (the last batch of an epoch may be smaller).
    weight_decay : float
        AdamW's decoupled weight decay.
    seed : int
        Seeds the initial weights and each epoch's order of the readings.
    device : str
        Where it trains ("cpu" or "cuda"); the fitted encoder moves to the readings' device.

    Attributes (after ``fit``, besides the base class's)
    ----------------------------------------------------
    encoder_, decoder_ : torch.nn.Sequential, on CPU, in eval mode
    loss_curve_ : list of float
        Mean squared reconstruction error of each epoch (averaged over its batches).
    reconstruction_error_ : float
        Mean squared error of the trained autoencoder on all training readings.
    """

    def __init__(self, dim: int = 2, hidden: tuple | list = (64, 32), activation: str = "tanh",
                 epochs: int = 300, lr: float = 3e-3, batch_size: int = 128,
                 weight_decay: float = 0.0, seed: int = 0, device: str = "cpu", **kwargs):
        super().__init__(dim=dim, **kwargs)
        self.hidden = hidden
        self.activation = activation
        self.epochs = epochs
        self.lr = lr
        self.batch_size = batch_size
        self.weight_decay = weight_decay
        self.seed = seed
        self.device = device

    def get_params(self) -> dict:
        params = super().get_params()
        params["hidden"] = list(params["hidden"])    # a YAML list and a tuple: one cache key
        return params

    def _check_params(self, n_features: int) -> None:
        super()._check_params(n_features)
        hidden = self.hidden
        if isinstance(hidden, int | str) or not all(is_integer(w) and w >= 1 for w in hidden):
            raise UserError(f"hidden = {hidden!r}: expected a list of widths >= 1, "
                             "e.g. [64, 32]")
        if self.activation not in ACTIVATIONS:
            raise UserError(f"activation = {self.activation!r}: expected one of "
                             f"{tuple(ACTIVATIONS)}")
        for name in ("epochs", "batch_size"):
            value = getattr(self, name)
            if not is_integer(value) or value < 1:
                raise UserError(f"{name} = {value!r}: expected an integer >= 1")
        if not _is_real(self.lr) or not self.lr > 0:
            raise UserError(f"lr = {self.lr!r}: expected a finite number > 0")
        if not _is_real(self.weight_decay) or self.weight_decay < 0:
            raise UserError(f"weight_decay = {self.weight_decay!r}: expected a finite "
                             "number >= 0")
        if not is_integer(self.seed):
            raise UserError(f"seed = {self.seed!r}: expected an integer")
        if str(self.device).split(":")[0] not in ("cpu", "cuda"):
            raise UserError(f"device = {self.device!r}: expected cpu or cuda")
        if str(self.device).startswith("cuda") and not torch.cuda.is_available():
            raise UserError(f"device = {self.device!r}, but torch sees no CUDA device")

    # -- fitting --------------------------------------------------------------------------
    def _networks(self, n_features: int) -> tuple[nn.Sequential, nn.Sequential]:
        widths = [n_features, *map(int, self.hidden), int(self.dim)]
        act = ACTIVATIONS[self.activation]
        encoder, decoder = [], []
        for a, b in zip(widths[:-1], widths[1:], strict=True):
            encoder += [nn.Linear(a, b), act()]
        back = widths[::-1]
        for a, b in zip(back[:-1], back[1:], strict=True):
            decoder += [nn.Linear(a, b), act()]
        encoder[-1] = nn.Identity()          # the images: linear, unbounded
        decoder[-1] = nn.Sigmoid()           # readings lie in [0, 1]
        return nn.Sequential(*encoder), nn.Sequential(*decoder)

    def min_readings(self) -> tuple[int, str]:
        return 2, "the translation's nearest two"     # minibatches of any count train

    def _embed(self, X: np.ndarray) -> np.ndarray:

        device = torch.device(self.device)
        started = time.perf_counter()
        with _one_thread_on(device), torch.random.fork_rng(devices=[]):
            torch.manual_seed(int(self.seed))       # the initial weights, from seed alone
            encoder, decoder = self._networks(X.shape[1])
            gen = torch.Generator().manual_seed(int(self.seed) + 1)
            data = torch.from_numpy(X).float().to(device)
            encoder.to(device).train()
            decoder.to(device).train()
            params = [*encoder.parameters(), *decoder.parameters()]
            optimizer = torch.optim.AdamW(params, lr=float(self.lr),
                                          weight_decay=float(self.weight_decay))
            n, batch = data.shape[0], int(self.batch_size)
            curve = []
            bar = tqdm(range(int(self.epochs)), desc="autoencoder", unit="epoch", disable=None,
                       leave=False)            # disable=None: a bar on a terminal only
            for _ in bar:
                order = torch.randperm(n, generator=gen).to(device)
                total = torch.zeros((), device=device)
                for start in range(0, n, batch):
                    x = data[order[start:start + batch]]
                    loss = torch.mean((decoder(encoder(x)) - x) ** 2)
                    optimizer.zero_grad(set_to_none=True)
                    loss.backward()
                    optimizer.step()
                    total += loss.detach() * x.shape[0]
                curve.append(float(total) / n)
                bar.set_postfix(loss=f"{curve[-1]:.3e}", refresh=False)
            bar.close()
            encoder.eval()
            decoder.eval()
            with torch.no_grad():
                codes = encoder(data)
                self.reconstruction_error_ = float(torch.mean((decoder(codes) - data) ** 2))
        self.encoder_ = encoder.cpu()
        self.decoder_ = decoder.cpu()
        self.loss_curve_ = curve
        log.info("autoencoder %s: %d epochs on %d readings in %.1f s (%s), reconstruction MSE "
                 "%.3g (first epoch %.3g)", [X.shape[1], *self.hidden, self.dim], len(curve),
                 n, time.perf_counter() - started, device, self.reconstruction_error_, curve[0])
        return codes.double().cpu().numpy()

    # -- the encoder as the out-of-sample map ---------------------------------------------
    def _native_images(self, x: torch.Tensor) -> torch.Tensor:
        encoder, y_min, y_range = self._encoder_on(x.device)
        with torch.no_grad():
            return (encoder(x.float()) - y_min) / y_range

    def _native(self, X: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            return self.encoder_(torch.from_numpy(X).float()).double().numpy()

    def _encoder_on(self, device: torch.device):
        cache = self.__dict__.setdefault("_on_device", {})
        key = f"encoder:{device}"
        if key not in cache:
            cache[key] = (copy.deepcopy(self.encoder_).to(device),
                          torch.as_tensor(self.y_min_, dtype=torch.float32, device=device),
                          torch.as_tensor(self.y_range_, dtype=torch.float32, device=device))
        return cache[key]

    def reconstruction_error(self, readings) -> float:
        """Mean squared error of decoding the encoded ``readings`` [B, D]."""
        x = torch.from_numpy(_as_numpy(readings)).float()
        with torch.no_grad():
            return float(torch.mean((self.decoder_(self.encoder_(x)) - x) ** 2))


@contextlib.contextmanager
def _one_thread_on(device: torch.device):
    if device.type != "cpu":
        yield
        return
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        yield
    finally:
        torch.set_num_threads(threads)



def _is_real(value) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
