"""A small fully connected network in numpy with a hand-written backward pass, and Adam.

The network is ``Linear → act → [dropout] → … → Linear → [tanh]``, batched over rows: inputs
are ``(batch x in_dim)`` and outputs ``(batch x out_dim)``. All parameters of one network live in
one flat array (``MLP.params``) and the weight matrices and bias vectors are views into it;
gradients live in a second flat array of the same layout (``MLP.grads``). That makes Adam and the
soft target update a handful of vectorized operations over the whole network instead of a loop
over layers.

Forward activations are kept in buffers preallocated per batch size and reused, so a training
step allocates (almost) nothing. The price is that arrays returned by ``forward``/``backward`` are
owned by the network and overwritten by the next call with the same batch size: copy them if you
keep them.

Weights and biases are initialised as PyTorch's ``nn.Linear`` does (uniform in ±1/√fan_in), which is
what stable-baselines3's DDPG uses, optionally with a smaller final layer (Lillicrap et al., 2016,
used ±3e-3).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

Activation = Literal["relu", "tanh"]
ACTIVATIONS: tuple[str, ...] = ("relu", "tanh")


def _layer_views(flat: np.ndarray, sizes: Sequence[int]) -> list[np.ndarray]:
    """Per-layer ``((fan_in + 1) x fan_out)`` views into a flat array: weights, then bias row."""
    blocks = []
    offset = 0
    for fan_in, fan_out in zip(sizes[:-1], sizes[1:], strict=True):
        n = (fan_in + 1) * fan_out
        blocks.append(flat[offset : offset + n].reshape(fan_in + 1, fan_out))
        offset += n
    return blocks


def _matmul_into(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    """``out = a @ b`` for ``a`` of shape ``(batch x k)`` and ``b`` of shape ``(k x n)``.

    With ``k == 1`` (back-propagating a critic's single output) the product is an outer product:
    numpy's broadcast multiply computes it with the same single rounding per element as sgemm
    does, and OpenBLAS's sgemm over one column is about ten times slower than it.
    """
    if a.shape[1] == 1:
        np.multiply(a, b, out=out)
    else:
        np.matmul(a, b, out=out)


@dataclass
class _Workspace:
    """Buffers for one batch size; reused by every forward/backward of that size.

    Layer inputs carry a trailing column of ones, so that one matmul with a layer's
    ``((fan_in + 1) x fan_out)`` block (weights, then the bias row) computes ``h W + b``, and one
    matmul with the input's transpose gives the weight and the bias gradient together. The matmul
    writes into the first ``width`` columns (BLAS takes the row stride); the element-wise work then
    runs over the whole contiguous ``width + 1`` columns, about twice as fast in numpy as over a
    column slice. ReLU keeps the ones column at 1 by itself; tanh needs it reset.
    """

    x_aug: np.ndarray  # the network input (inputs concatenated) and ones, (batch x in_dim+1)
    acts: list[np.ndarray]  # hidden activations before dropout, and ones, (batch x width_i+1)
    outs: list[np.ndarray]  # after dropout (the same arrays as ``acts`` if no dropout)
    relu_masks: list[np.ndarray]  # 1.0 where the pre-activation was > 0, (batch x width_i+1)
    keep: list[np.ndarray]  # boolean scratch, (batch x width_i+1)
    drop_masks: list[np.ndarray]  # dropout keep-masks scaled by 1/(1-p), ones column 1
    uniforms: list[np.ndarray]  # dropout uniforms, (batch x width_i+1)
    grad_outs: list[np.ndarray]  # dL/d(hidden output); the last column is unused scratch
    scratch: list[np.ndarray]  # float scratch for the tanh derivative, (batch x width_i+1)
    y: np.ndarray  # network output, (batch x out_dim)
    grad_y: np.ndarray  # dL/d(pre-activation output), (batch x out_dim)
    grad_x: np.ndarray  # dL/dx, (batch x in_dim)
    dropped: bool  # whether the last forward applied dropout
    ready: bool  # whether a forward has filled this workspace


class MLP:
    """Fully connected network with a hand-written backward pass.

    Args:
        in_dim: input width.
        hidden: widths of the hidden layers, e.g. ``(400, 300)``; may be empty (a linear model).
        out_dim: output width.
        rng: generator for the initial weights.
        activation: hidden activation, ``"relu"`` or ``"tanh"``.
        dropout: probability of zeroing each hidden unit when ``forward`` is given a ``dropout_rng``
            (inverted dropout: kept units are scaled by 1/(1-p), so evaluation needs no rescaling).
        tanh_output: squash the output with tanh (an actor whose actions live in [-1, 1]).
        final_layer_init: if given, the last layer's weights and biases are drawn uniformly from
            ±final_layer_init instead of ±1/√fan_in.
        dtype: ``np.float32`` for training, ``np.float64`` for finite-difference tests.

    Attributes:
        params: all parameters, flat, shape ``(n_params,)``; layer i is a row-major
            ``((fan_in + 1) x fan_out)`` block: its weights, then its bias as the last row.
        grads: gradients written by ``backward``, same layout as ``params``.
        layers: per layer, the ``((fan_in + 1) x fan_out)`` views into ``params``.
        weights: per layer, views into ``params`` of shape ``(fan_in x fan_out)``.
        biases: per layer, views into ``params`` of shape ``(fan_out,)``.
        layer_grads, weight_grads, bias_grads: the matching views into ``grads``.
    """

    def __init__(
        self,
        in_dim: int,
        hidden: Sequence[int],
        out_dim: int,
        *,
        rng: np.random.Generator,
        activation: Activation = "relu",
        dropout: float = 0.0,
        tanh_output: bool = False,
        final_layer_init: float | None = None,
        dtype: type[np.floating] = np.float32,
    ) -> None:
        if activation not in ACTIVATIONS:
            raise ValueError(f"activation must be one of {ACTIVATIONS}, got {activation!r}")
        if not 0.0 <= dropout < 1.0:
            raise ValueError(f"dropout must be in [0, 1), got {dropout!r}")
        sizes = [int(in_dim), *(int(h) for h in hidden), int(out_dim)]
        if any(s <= 0 for s in sizes):
            raise ValueError(f"layer sizes must be positive, got {sizes}")
        self.sizes: tuple[int, ...] = tuple(sizes)
        self.activation: Activation = activation
        self.dropout = float(dropout)
        self.tanh_output = bool(tanh_output)
        self.dtype = np.dtype(dtype)
        n_params = sum((a + 1) * b for a, b in zip(sizes[:-1], sizes[1:], strict=True))
        self.params = np.zeros(n_params, dtype=self.dtype)
        self.grads = np.zeros(n_params, dtype=self.dtype)
        self._make_views()
        for i, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            last = i == len(self.weights) - 1
            bound = (
                final_layer_init
                if last and final_layer_init is not None
                else 1.0 / np.sqrt(w.shape[0])
            )
            w[...] = rng.uniform(-bound, bound, size=w.shape)
            b[...] = rng.uniform(-bound, bound, size=b.shape)

    def _make_views(self) -> None:
        self.layers = _layer_views(self.params, self.sizes)
        self.layer_grads = _layer_views(self.grads, self.sizes)
        self.weights = [blk[:-1] for blk in self.layers]
        self.biases = [blk[-1] for blk in self.layers]
        self.weight_grads = [blk[:-1] for blk in self.layer_grads]
        self.bias_grads = [blk[-1] for blk in self.layer_grads]
        self._workspaces: dict[int, _Workspace] = {}

    @property
    def in_dim(self) -> int:
        return self.sizes[0]

    @property
    def out_dim(self) -> int:
        return self.sizes[-1]

    @property
    def n_layers(self) -> int:
        """Number of Linear layers (hidden layers + 1)."""
        return len(self.layers)

    def clone(self) -> MLP:
        """An independent copy with the same parameters (own buffers), e.g. a target network."""
        other = object.__new__(MLP)
        other.sizes = self.sizes
        other.activation = self.activation
        other.dropout = self.dropout
        other.tanh_output = self.tanh_output
        other.dtype = self.dtype
        other.params = self.params.copy()
        other.grads = np.zeros_like(self.grads)
        other._make_views()
        return other

    def _workspace(self, batch: int) -> _Workspace:
        ws = self._workspaces.get(batch)
        if ws is None:
            widths = self.sizes[1:-1]
            dt = self.dtype
            has_dropout = self.dropout > 0

            def augmented() -> list[np.ndarray]:
                return [np.ones((batch, w + 1), dtype=dt) for w in widths]

            acts = augmented()
            ws = _Workspace(
                x_aug=np.ones((batch, self.in_dim + 1), dtype=dt),
                acts=acts,
                outs=augmented() if has_dropout else acts,
                relu_masks=augmented() if self.activation == "relu" else [],
                keep=[np.ones((batch, w + 1), dtype=bool) for w in widths],
                drop_masks=augmented() if has_dropout else [],
                uniforms=augmented() if has_dropout else [],
                grad_outs=augmented(),
                scratch=augmented() if self.activation == "tanh" else [],
                y=np.zeros((batch, self.out_dim), dtype=dt),
                grad_y=np.zeros((batch, self.out_dim), dtype=dt),
                grad_x=np.zeros((batch, self.in_dim), dtype=dt),
                dropped=False,
                ready=False,
            )
            self._workspaces[batch] = ws
        return ws

    def forward(
        self, *inputs: np.ndarray, dropout_rng: np.random.Generator | None = None
    ) -> np.ndarray:
        """Evaluate the network on a batch.

        Args:
            inputs: one or more arrays of shape ``(batch x k_j)`` with ``sum k_j == in_dim``,
                concatenated along columns in the order given (e.g. a critic's observation and
                action) and cast to the network's dtype; copied, so they may change afterwards.
            dropout_rng: pass the run's generator to apply dropout (training mode); ``None`` is
                evaluation mode. Ignored when ``dropout == 0``.

        Returns:
            Outputs, shape ``(batch x out_dim)``; a buffer overwritten by the next forward of the
            same batch size.
        """
        batch = inputs[0].shape[0]
        ws = self._workspace(batch)
        col = 0
        for x in inputs:
            if x.ndim != 2 or x.shape[0] != batch:
                raise ValueError(f"inputs must be (batch x k) with one batch size, got {x.shape}")
            ws.x_aug[:, col : col + x.shape[1]] = x
            col += x.shape[1]
        if col != self.in_dim:
            raise ValueError(f"inputs have {col} columns in all, the network takes {self.in_dim}")
        ws.dropped = dropout_rng is not None and self.dropout > 0
        ws.ready = True
        inp = ws.x_aug
        for i in range(self.n_layers - 1):
            a = ws.acts[i]
            np.matmul(inp, self.layers[i], out=a[:, :-1])
            if self.activation == "relu":
                # Mask, then multiply: about twice as fast as np.maximum here, and the float mask
                # is what the backward pass multiplies by. relu(1) = 1 keeps the ones column.
                np.greater(a, 0, out=ws.keep[i])
                np.copyto(ws.relu_masks[i], ws.keep[i])
                a *= ws.relu_masks[i]
            else:
                np.tanh(a, out=a)
                a[:, -1] = 1.0
            if ws.dropped:
                assert dropout_rng is not None
                mask = ws.drop_masks[i]
                dropout_rng.random(out=ws.uniforms[i], dtype=self.dtype)
                np.greater_equal(ws.uniforms[i], self.dropout, out=ws.keep[i])
                np.multiply(ws.keep[i], 1.0 / (1.0 - self.dropout), out=mask)
                mask[:, -1] = 1.0
                np.multiply(a, mask, out=ws.outs[i])
            inp = ws.outs[i]
        y = ws.y
        np.matmul(inp, self.layers[-1], out=y)
        if self.tanh_output:
            np.tanh(y, out=y)
        return y

    def predict(self, x: np.ndarray) -> np.ndarray:
        """Evaluation-mode output for a few rows, e.g. one observation when acting.

        Allocates small arrays instead of using the training buffers (so it does not disturb a
        pending ``backward``), and uses one ``np.maximum`` per ReLU, which is cheapest for few rows.

        Args:
            x: inputs, shape ``(batch x in_dim)``, any real dtype (cast to the network's).

        Returns:
            A new array, shape ``(batch x out_dim)``.
        """
        h = np.asarray(x, dtype=self.dtype)
        if h.ndim != 2 or h.shape[1] != self.in_dim:
            raise ValueError(f"x must be (batch x {self.in_dim}), got {h.shape}")
        for i in range(self.n_layers - 1):
            h = h @ self.weights[i]
            h += self.biases[i]
            if self.activation == "relu":
                np.maximum(h, 0, out=h)
            else:
                np.tanh(h, out=h)
        y = h @ self.weights[-1]
        y += self.biases[-1]
        if self.tanh_output:
            np.tanh(y, out=y)
        return y

    def backward(
        self, grad_y: np.ndarray, *, param_grads: bool = True, input_grad: bool | slice = False
    ) -> np.ndarray | None:
        """Back-propagate through the last ``forward`` of this batch size.

        Args:
            grad_y: dL/d(output), shape ``(batch x out_dim)``.
            param_grads: write dL/dθ into ``grads`` (overwriting, not accumulating). Off when only
                the input gradient is wanted, e.g. dQ/da for the actor update.
            input_grad: also compute dL/dx: ``True`` for every input column, or a slice of them
                (a critic's action columns: dQ/da without dQ/ds).

        Returns:
            dL/dx, shape ``(batch x in_dim)`` or ``(batch x len(slice))`` (a view of a reused
            buffer), if ``input_grad``; else ``None``.
        """
        ws = self._workspaces.get(grad_y.shape[0])
        if ws is None or not ws.ready:
            raise RuntimeError("backward called before forward for this batch size")
        if self.tanh_output:
            gz = ws.grad_y
            np.multiply(ws.y, ws.y, out=gz)
            np.subtract(1.0, gz, out=gz)
            gz *= grad_y
        else:
            gz = grad_y
        for i in range(self.n_layers - 1, -1, -1):
            if param_grads:
                inp = ws.x_aug if i == 0 else ws.outs[i - 1]
                np.matmul(inp.T, gz, out=self.layer_grads[i])  # weights and bias row at once
            if i == 0:
                if input_grad is False:
                    return None
                cols = slice(None) if input_grad is True else input_grad
                grad_x = ws.grad_x[:, cols]
                _matmul_into(gz, self.weights[0][cols].T, grad_x)
                return grad_x
            # Through the whole block, bias row included: the extra last column is never read.
            g = ws.grad_outs[i - 1]
            _matmul_into(gz, self.layers[i].T, g)
            if ws.dropped:
                g *= ws.drop_masks[i - 1]
            if self.activation == "relu":
                g *= ws.relu_masks[i - 1]
            else:
                a = ws.acts[i - 1]
                s = ws.scratch[i - 1]
                np.multiply(a, a, out=s)
                np.subtract(1.0, s, out=s)
                g *= s
            gz = g[:, :-1]
        return None  # unreachable: the loop returns at i == 0


class Adam:
    """Adam (Kingma & Ba, 2015) with bias correction, in place on a flat parameter array.

    The update is PyTorch's, ``p -= lr/(1-β1^t) · m / (√v/√(1-β2^t) + ε)`` with
    ``m ← β1 m + (1-β1) g`` and ``v ← β2 v + (1-β2) g²``, computed in fewer element-wise passes:

    * the moments are kept without their ``(1-β)`` factors, ``M = m/(1-β1)`` and ``V = v/(1-β2)``,
      so that each is two passes (``M ← β1 M + g``; ``V ← β2 V + g²``, the square in a third);
    * the constant factors of the step are gathered into two scalars per step,
      ``p -= k · M / (√V + e)`` with ``k = lr (1-β1)/(1-β1^t) · r``, ``e = ε r`` and
      ``r = √((1-β2^t)/(1-β2))``: five passes.

    Ten passes in all, against thirteen for the formula written out; the values are the same up to
    float32 rounding (``tests/agents/test_mlp.py`` checks them against the formula in float64).

    ``step`` runs its passes block by block (``block`` elements at a time) rather than each over
    the whole vector: a [400, 300] network's parameters, gradients and moments are 520 KB each,
    and whole-vector passes stream them through the cache once per pass, while one block's arrays
    stay in the core's cache from its first pass to its last, and the scratch is one block long.
    Every element goes through the same operations in the same order either way, so the result is
    bit-identical to whole-vector passes (``block=0``).

    Args:
        params: parameters to update in place, shape ``(n,)``.
        grads: the array ``step`` reads gradients from, shape ``(n,)`` (e.g. ``MLP.grads``).
        lr: learning rate.
        beta1, beta2: decay rates of the first and second moment estimates.
        eps: added to the denominator.
        block: elements per block of ``step`` (0: the whole vector at once).

    Attributes:
        m, v: the moment estimates without their ``(1-β)`` factors, ``M`` and ``V`` above, shape
            ``(n,)``; ``moments()`` gives PyTorch's ``m`` and ``v``.
        t: steps taken.
        blocks: the slices of ``params`` that ``step`` updates one after another.
    """

    def __init__(
        self,
        params: np.ndarray,
        grads: np.ndarray,
        *,
        lr: float,
        beta1: float = 0.9,
        beta2: float = 0.999,
        eps: float = 1e-8,
        block: int = 32_768,
    ) -> None:
        if params.shape != grads.shape or params.ndim != 1:
            raise ValueError(
                f"params and grads must be equal flat arrays, got {params.shape}, {grads.shape}"
            )
        if isinstance(block, bool) or not isinstance(block, int) or block < 0:
            raise ValueError(f"block must be an int >= 0, got {block!r}")
        self.params = params
        self.grads = grads
        self.lr = float(lr)
        self.beta1 = float(beta1)
        self.beta2 = float(beta2)
        self.eps = float(eps)
        self.m = np.zeros_like(params)
        self.v = np.zeros_like(params)
        self.t = 0
        n = params.shape[0]
        size = block if 0 < block < n else max(n, 1)
        self.blocks: tuple[slice, ...] = tuple(
            slice(i, min(i + size, n)) for i in range(0, n, size)
        )
        tmp = np.zeros(size, dtype=params.dtype)
        # views made once: slicing five arrays per block at every step costs more than a small
        # block's arithmetic
        self._views = [
            (params[s], grads[s], self.m[s], self.v[s], tmp[: s.stop - s.start])
            for s in self.blocks
        ]

    def moments(self) -> tuple[np.ndarray, np.ndarray]:
        """PyTorch's first and second moment estimates ``m``, ``v`` (new arrays)."""
        return (1.0 - self.beta1) * self.m, (1.0 - self.beta2) * self.v

    def step(self, *, then: Callable[[slice], None] | None = None) -> None:
        """One update from the current ``grads``.

        Args:
            then: called with each block's slice as soon as that block of ``params`` is updated,
                while it is still in cache (DDPG's soft target update rides along this way).
        """
        self.t += 1
        b1, b2 = self.beta1, self.beta2
        r = math.sqrt((1.0 - b2**self.t) / (1.0 - b2))
        k = self.lr * (1.0 - b1) / (1.0 - b1**self.t) * r
        e = self.eps * r
        for (p, g, m, v, tmp), block in zip(self._views, self.blocks, strict=True):
            m *= b1
            m += g
            np.multiply(g, g, out=tmp)
            v *= b2
            v += tmp
            np.sqrt(v, out=tmp)
            tmp += e
            np.divide(m, tmp, out=tmp)
            tmp *= k
            p -= tmp
            if then is not None:
                then(block)
