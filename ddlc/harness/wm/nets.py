"""The networks of the learned world model (torch, CPU).

* :class:`Encoder` -- 64x64 RGB -> latent ``z`` (D = 2K + F): a small conv net whose last layer
  gives K heat maps turned into image coordinates by a spatial soft-argmax (the keypoints), plus
  F colour features from the average- and max-pooled feature maps.
* :class:`Decoder` -- the ``ae`` objective's reconstruction head: Gaussian blobs at the
  keypoints, a learned static background and the pooled features -> a 32x32 RGB frame.
* :class:`MLP` -- the probes (cube xy regression, sign classification) on frozen latents.
* :class:`Transition` -- the action-conditioned residual latent transition
  ``z' = z + f(z, a)``; ``f`` sees the stroke in the frame of the cube the frozen xy probe reads
  off ``z`` (where the stroke starts relative to the cube, along and across its direction).
  With ``latent=2`` and the identity as "probe" it is the ``wm-state`` ablation's state MLP.
"""

from __future__ import annotations

from collections.abc import Callable

import torch
from torch import nn
from torch.nn import functional as F

#: Metres: scale of positions and stroke offsets fed to the networks.
POS_SCALE = 0.2
#: Metres: scale of the stroke's offset from the cube (about one cube side).
REL_SCALE = 0.1
#: Metres: scale of the push length.
LEN_SCALE = 0.09


def images_to_float(images: torch.Tensor) -> torch.Tensor:
    """(B,H,W,3) uint8 -> (B,3,H,W) float in [0,1]."""
    return images.permute(0, 3, 1, 2).float().div_(255.0)


def _grid(n: int, device: torch.device) -> torch.Tensor:
    return torch.linspace(-1.0, 1.0, n, device=device)


class Encoder(nn.Module):
    """Conv net + spatial soft-argmax keypoints + pooled colour features: image -> z (B, 2K+F)."""

    def __init__(self, keypoints: int = 16, features: int = 32, width: int = 32) -> None:
        super().__init__()
        self.keypoints = keypoints
        self.features = features
        self.c1 = nn.Conv2d(3, width // 2, 4, stride=2, padding=1)
        self.c2 = nn.Conv2d(width // 2, width, 3, padding=1)
        self.c3 = nn.Conv2d(width, width, 3, padding=1)
        self.kp = nn.Conv2d(width, keypoints, 1)
        self.pool = nn.Linear(2 * width, features)

    @property
    def dim(self) -> int:
        return 2 * self.keypoints + self.features

    def forward(self, images: torch.Tensor) -> torch.Tensor:
        """``images``: (B,H,W,3) uint8 or (B,3,H,W) float in [0,1]."""
        x = images_to_float(images) if images.dtype == torch.uint8 else images
        h = F.relu(self.c1(x))
        h = F.relu(self.c2(h))
        h = F.relu(self.c3(h))
        logits = self.kp(h)
        b, k, hh, ww = logits.shape
        p = torch.softmax(logits.reshape(b, k, hh * ww), dim=2).reshape(b, k, hh, ww)
        kx = (p.sum(dim=2) * _grid(ww, x.device)).sum(dim=2)
        ky = (p.sum(dim=3) * _grid(hh, x.device)).sum(dim=2)
        pooled = torch.cat([h.mean(dim=(2, 3)), h.amax(dim=(2, 3))], dim=1)
        f = torch.tanh(self.pool(pooled))
        return torch.cat([torch.stack([kx, ky], dim=2).reshape(b, 2 * k), f], dim=1)


#: The ``ae`` decoder's frame side (px): training targets are the frames averaged down to it.
DECODER_SIZE = 32


class Decoder(nn.Module):
    """Keypoints and features -> a (B,3,S,S) frame (the ``ae`` objective's reconstruction)."""

    def __init__(self, keypoints: int = 16, features: int = 32, size: int = DECODER_SIZE, width: int = 32,
                 sigma: float = 0.08) -> None:
        super().__init__()
        self.keypoints = keypoints
        self.size = size
        self.sigma = sigma
        self.background = nn.Parameter(torch.zeros(1, 8, size, size))
        self.fc = nn.Linear(features, 8)
        self.d1 = nn.Conv2d(keypoints + 16, width, 3, padding=1)
        self.d2 = nn.Conv2d(width, width, 3, padding=1)
        self.d3 = nn.Conv2d(width, 3, 3, padding=1)

    def forward(self, z: torch.Tensor) -> torch.Tensor:
        b = z.shape[0]
        k = self.keypoints
        kp = z[:, : 2 * k].reshape(b, k, 2)
        g = _grid(self.size, z.device)
        dx = (g[None, None, None, :] - kp[:, :, 0, None, None]) ** 2
        dy = (g[None, None, :, None] - kp[:, :, 1, None, None]) ** 2
        blobs = torch.exp(-(dx + dy) / (2 * self.sigma**2))
        f = self.fc(z[:, 2 * k :])[:, :, None, None].expand(b, 8, self.size, self.size)
        h = torch.cat([blobs, self.background.expand(b, -1, -1, -1), f], dim=1)
        h = F.relu(self.d1(h))
        h = F.relu(self.d2(h))
        return torch.sigmoid(self.d3(h))


class MLP(nn.Module):
    """A plain MLP (the probes)."""

    def __init__(self, inp: int, out: int, hidden: int = 128, layers: int = 2) -> None:
        super().__init__()
        mods: list[nn.Module] = []
        d = inp
        for _ in range(layers):
            mods += [nn.Linear(d, hidden), nn.ReLU()]
            d = hidden
        mods.append(nn.Linear(d, out))
        self.net = nn.Sequential(*mods)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.net(x)


def plain_layers(mlp: MLP) -> list[tuple[torch.Tensor, torch.Tensor]] | None:
    """The (weight, bias) of each ``Linear`` of ``mlp`` when it is the plain shape ``MLP`` builds
    (Linear, ReLU, ..., Linear), else ``None``."""
    mods = list(mlp.net)
    plain = len(mods) % 2 == 1 and all(
        isinstance(m, nn.Linear) if i % 2 == 0 else isinstance(m, nn.ReLU) for i, m in enumerate(mods))
    return [(m.weight, m.bias) for m in mods[::2]] if plain else None


def run_layers(x: torch.Tensor, layers: list[tuple[torch.Tensor, torch.Tensor]]) -> torch.Tensor:
    """``MLP.forward`` from :func:`plain_layers`, without the module calls: the same
    ``F.linear`` calls and the ReLU in place on their fresh outputs, so the same bits."""
    last = len(layers) - 1
    for i, (w, b) in enumerate(layers):
        x = F.linear(x, w, b)
        if i < last:
            x = x.relu_()
    return x


def stroke_features(xy: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
    """The stroke in the cube's frame: (B,2) centres, (B,4) strokes -> (B,11) features.

    Raw stroke (scaled), the start's offset from the centre, that offset along and across the
    stroke's direction, the direction and the push length.
    """
    start, d = actions[:, :2], actions[:, 2:]
    length = d.norm(dim=1, keepdim=True).clamp_min(1e-9)
    u = d / length
    rel = (xy - start) / REL_SCALE
    along = (rel * u).sum(dim=1, keepdim=True)
    across = rel[:, :1] * u[:, 1:] - rel[:, 1:] * u[:, :1]
    return torch.cat([actions / POS_SCALE, rel, along, across, u, length / LEN_SCALE], dim=1)


N_STROKE_FEATURES = 11


class Transition(nn.Module):
    """Residual latent transition ``zn' = zn + f(zn, stroke features)`` on standardised latents.

    ``zn`` is the latent standardised with the encoder's statistics (``mean``/``std`` buffers);
    ``position(zn)`` is the frozen xy probe, used to put the stroke in the cube's frame.
    """

    def __init__(self, latent: int, hidden: int = 256, layers: int = 3) -> None:
        super().__init__()
        self.latent = latent
        self.f = MLP(latent + N_STROKE_FEATURES, latent, hidden=hidden, layers=layers)
        nn.init.zeros_(self.f.net[-1].weight)
        nn.init.zeros_(self.f.net[-1].bias)

    def forward(self, zn: torch.Tensor, actions: torch.Tensor,
                position: Callable[[torch.Tensor], torch.Tensor]) -> torch.Tensor:
        feats = stroke_features(position(zn), actions)
        return zn + self.f(torch.cat([zn, feats], dim=1))

    def forward_blocks(self, zn: torch.Tensor, actions: torch.Tensor,
                       position: Callable[[torch.Tensor], torch.Tensor]) -> torch.Tensor:
        """Block ``j`` of ``actions`` (B,K,4) from latent row ``j`` of ``zn`` (B,D) -> (B*K,D).

        The same map as :meth:`forward` on the rows repeated K times, but the node-only work --
        ``position(zn)`` and the latent's share of the first layer, ``W[:, :D] @ zn`` -- runs on
        the B rows once instead of on all B*K.
        """
        b, k = actions.shape[:2]
        flat = actions.reshape(b * k, 4)
        xy = position(zn).repeat_interleave(k, dim=0)
        feats = stroke_features(xy, flat)
        first = self.f.net[0]
        d = self.latent
        node = F.linear(zn, first.weight[:, :d], first.bias).repeat_interleave(k, dim=0)
        h = torch.addmm(node, feats, first.weight[:, d:].t())
        return zn.repeat_interleave(k, dim=0) + self.f.net[1:](h)

