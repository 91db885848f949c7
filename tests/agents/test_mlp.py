"""The numpy MLP's backward pass against finite differences, and Adam."""

from __future__ import annotations

import numpy as np
import pytest

from mjinspect.agents.ddpg.mlp import MLP, Adam


def _numeric_grad(f, x: np.ndarray, eps: float = 1e-6) -> np.ndarray:
    """Central differences of scalar f() w.r.t. every entry of x (modified in place, restored)."""
    grad = np.zeros_like(x)
    flat, gflat = x.reshape(-1), grad.reshape(-1)
    for j in range(flat.size):
        orig = flat[j]
        flat[j] = orig + eps
        plus = f()
        flat[j] = orig - eps
        minus = f()
        flat[j] = orig
        gflat[j] = (plus - minus) / (2 * eps)
    return grad


@pytest.mark.parametrize("activation", ["relu", "tanh"])
@pytest.mark.parametrize("tanh_output", [False, True])
@pytest.mark.parametrize("dropout", [0.0, 0.3])
def test_gradients_match_finite_differences(activation, tanh_output, dropout):
    rng = np.random.default_rng(0)
    net = MLP(
        5,
        (7, 6),
        3,
        rng=rng,
        activation=activation,
        tanh_output=tanh_output,
        dropout=dropout,
        dtype=np.float64,
    )
    obs = rng.standard_normal((4, 3))
    act = rng.standard_normal((4, 2))
    weights = rng.standard_normal((4, 3))

    def loss() -> float:
        # A fresh generator with one seed: the same dropout mask on every evaluation.
        drop_rng = np.random.default_rng(7) if dropout else None
        return float(np.sum(net.forward(obs, act, dropout_rng=drop_rng) * weights))

    loss()
    grad_in = net.backward(weights, input_grad=True).copy()
    grad_params = net.grads.copy()

    np.testing.assert_allclose(grad_params, _numeric_grad(loss, net.params), atol=1e-7, rtol=1e-6)
    np.testing.assert_allclose(grad_in[:, :3], _numeric_grad(loss, obs), atol=1e-7, rtol=1e-6)
    np.testing.assert_allclose(grad_in[:, 3:], _numeric_grad(loss, act), atol=1e-7, rtol=1e-6)
    # The gradients are not trivially zero (the check above would pass for a dead network).
    assert np.abs(grad_params).max() > 1e-3
    assert np.abs(grad_in).max() > 1e-3


def test_input_gradient_only_leaves_param_grads_untouched():
    rng = np.random.default_rng(1)
    net = MLP(4, (8,), 1, rng=rng, dtype=np.float64)
    x = rng.standard_normal((6, 4))
    net.forward(x)
    net.grads[...] = 123.0
    grad_in = net.backward(np.ones((6, 1)), param_grads=False, input_grad=True)
    assert np.all(net.grads == 123.0)
    np.testing.assert_allclose(
        grad_in, _numeric_grad(lambda: float(net.forward(x).sum()), x), atol=1e-7
    )


def test_layout_weights_and_biases_are_views_of_params():
    net = MLP(3, (4,), 2, rng=np.random.default_rng(0))
    assert net.params.size == (3 + 1) * 4 + (4 + 1) * 2
    net.biases[1][...] = 0.5
    net.weights[1][...] = 0.0
    out = net.forward(np.ones((2, 3), dtype=np.float32))
    np.testing.assert_array_equal(out, np.full((2, 2), 0.5, dtype=np.float32))
    assert net.params.dtype == np.float32 and out.dtype == np.float32


def test_float32_forward_agrees_with_float64():
    net32 = MLP(6, (32, 16), 2, rng=np.random.default_rng(3), tanh_output=True)
    net64 = MLP(6, (32, 16), 2, rng=np.random.default_rng(3), tanh_output=True, dtype=np.float64)
    np.testing.assert_allclose(net32.params, net64.params, rtol=1e-6)
    x = np.random.default_rng(4).standard_normal((10, 6))
    np.testing.assert_allclose(net32.forward(x), net64.forward(x), atol=1e-5)


@pytest.mark.parametrize("activation", ["relu", "tanh"])
def test_predict_matches_forward(activation):
    net = MLP(5, (16, 8), 2, rng=np.random.default_rng(0), activation=activation, tanh_output=True)
    x = np.random.default_rng(1).standard_normal((3, 5))
    np.testing.assert_allclose(net.predict(x), net.forward(x), rtol=1e-6, atol=1e-7)
    with pytest.raises(ValueError, match="5"):
        net.predict(np.ones((1, 4)))


def test_clone_is_independent():
    net = MLP(3, (5,), 2, rng=np.random.default_rng(0))
    twin = net.clone()
    x = np.ones((2, 3), dtype=np.float32)
    np.testing.assert_array_equal(net.forward(x), twin.forward(x))
    twin.params += 1.0
    assert not np.shares_memory(twin.params, net.params)
    assert np.all(twin.weights[0] == net.weights[0] + 1.0)  # views follow the clone's params
    assert not np.allclose(net.forward(x), twin.forward(x))


def test_dropout_training_vs_evaluation():
    net = MLP(4, (2000,), 1, rng=np.random.default_rng(0), activation="tanh", dropout=0.25,
              dtype=np.float64)  # fmt: skip
    x = np.ones((1, 4))
    a = net.forward(x).copy()
    np.testing.assert_array_equal(net.forward(x), a)  # evaluation mode: deterministic, no mask
    net.forward(x, dropout_rng=np.random.default_rng(0))
    # the last layer's weight gradient for dL/dy = 1 is that layer's input: the hidden units after
    # dropout; divided by the units without it (tanh: none is 0), the mask
    net.backward(np.ones((1, 1)))
    kept = net.weight_grads[-1][:, 0] / np.tanh(x @ net.weights[0] + net.biases[0])[0]
    assert abs(np.mean(kept == 0) - 0.25) < 0.03
    np.testing.assert_allclose(kept[kept > 0], 1 / 0.75)  # inverted dropout keeps the mean


def test_bad_input_width_is_rejected():
    net = MLP(3, (4,), 1, rng=np.random.default_rng(0))
    with pytest.raises(ValueError, match="3"):
        net.forward(np.ones((2, 4), dtype=np.float32))
    with pytest.raises(RuntimeError):
        MLP(3, (4,), 1, rng=np.random.default_rng(0)).backward(np.ones((2, 1), np.float32))


def test_adam_first_step_is_lr_times_sign():
    # Bias correction makes the first step exactly lr * g / (|g| + eps) per coordinate; without it
    # the step would be lr * 0.1 / sqrt(0.001) ≈ 3.2 lr.
    params = np.array([1.0, -2.0, 3.0])
    grads = np.array([0.5, -4.0, 1e-3])
    opt = Adam(params, grads, lr=0.01)
    opt.step()
    np.testing.assert_allclose(params, [1.0 - 0.01, -2.0 + 0.01, 3.0 - 0.01], rtol=1e-4)


def test_adam_minimises_a_quadratic():
    rng = np.random.default_rng(0)
    a = rng.standard_normal((8, 5))
    target = rng.standard_normal(5)
    b = a @ target
    params = np.zeros(5)
    grads = np.zeros(5)
    opt = Adam(params, grads, lr=0.05)
    for _ in range(3000):
        grads[...] = a.T @ (a @ params - b)
        opt.step()
    np.testing.assert_allclose(params, target, atol=1e-3)


def test_adam_trains_an_mlp_to_fit_a_function():
    rng = np.random.default_rng(0)
    net = MLP(1, (32,), 1, rng=rng)
    opt = Adam(net.params, net.grads, lr=1e-2)
    x = np.linspace(-2, 2, 64, dtype=np.float32).reshape(-1, 1)
    y = np.sin(2 * x)
    first = None
    for _ in range(1500):
        err = net.forward(x) - y
        loss = float(np.mean(err**2))
        first = loss if first is None else first
        net.backward(2 * err / len(x))
        opt.step()
    assert loss < 0.01 < first


@pytest.mark.parametrize("block", [1, 7, 64, 1000])
def test_blocked_adam_is_bit_identical_to_whole_vector_passes(block):
    rng = np.random.default_rng(0)
    start = rng.standard_normal(250).astype(np.float32)
    runs = []
    for size in (0, block):
        params, grads = start.copy(), np.zeros_like(start)
        opt = Adam(params, grads, lr=1e-3, block=size)
        seen: list[slice] = []
        for k in range(5):
            grads[...] = np.sin(params * (k + 1))
            opt.step(then=seen.append)
        runs.append((params, opt.m, opt.v))
        covered = np.zeros(250, dtype=int)
        for s in seen[: len(opt.blocks)]:
            covered[s] += 1
        np.testing.assert_array_equal(covered, 1)  # `then` saw every element once per step
    for whole, blocked in zip(*runs, strict=True):
        np.testing.assert_array_equal(whole, blocked)
    assert not np.array_equal(runs[0][0], start)


def test_adam_follows_the_formula():
    rng = np.random.default_rng(1)
    params = rng.standard_normal(40)
    grads = np.zeros(40)
    expected, m, v = params.copy(), np.zeros(40), np.zeros(40)
    opt = Adam(params, grads, lr=0.01, beta1=0.8, beta2=0.99, eps=1e-6, block=16)
    for t in range(1, 4):
        grads[...] = rng.standard_normal(40)
        opt.step()
        m = 0.8 * m + 0.2 * grads
        v = 0.99 * v + 0.01 * grads**2
        expected -= 0.01 / (1 - 0.8**t) * m / (np.sqrt(v) / np.sqrt(1 - 0.99**t) + 1e-6)
        np.testing.assert_allclose(params, expected, rtol=1e-12)
        for kept, formula in zip(opt.moments(), (m, v), strict=True):
            np.testing.assert_allclose(kept, formula, rtol=1e-12)


def test_adam_in_float32_stays_within_rounding_of_the_formula():
    # The fused passes round differently from the formula written out, by a few float32 ulps
    # per step, not more.
    rng = np.random.default_rng(4)
    start = rng.standard_normal(1000).astype(np.float32)
    params, grads = start.copy(), np.zeros_like(start)
    opt = Adam(params, grads, lr=1e-3)
    exact, m, v = start.astype(np.float64), np.zeros(1000), np.zeros(1000)
    for t in range(1, 51):
        g = np.sin(exact * t).astype(np.float32)
        grads[...] = g
        opt.step()
        m = 0.9 * m + 0.1 * g
        v = 0.999 * v + 0.001 * g.astype(np.float64) ** 2
        exact -= 1e-3 / (1 - 0.9**t) * m / (np.sqrt(v) / np.sqrt(1 - 0.999**t) + 1e-8)
    moved = np.abs(exact - start)
    assert moved.min() > 1e-4  # every parameter moved far past the tolerance below
    np.testing.assert_allclose(params, exact, rtol=0, atol=2e-6)


def test_backward_through_a_single_output_is_the_outer_product_matmul_gives():
    # The critic's one output is back-propagated by a broadcast multiply instead of a matmul over
    # one column: the result must be the matmul's to the bit.
    rng = np.random.default_rng(2)
    net = MLP(5, (7,), 1, rng=rng)
    x = rng.standard_normal((9, 5)).astype(np.float32)
    net.forward(x)
    gy = rng.standard_normal((9, 1)).astype(np.float32)
    gx = net.backward(gy, input_grad=True).copy()
    h = np.maximum(x @ net.weights[0] + net.biases[0], 0)
    g_hidden = np.matmul(gy, net.weights[1].T) * (h > 0)
    np.testing.assert_array_equal(gx, np.matmul(g_hidden, net.weights[0].T))


def test_the_gradient_of_some_input_columns_is_those_columns_of_the_whole_gradient():
    # The actor's update takes dQ/da through the critic's action columns only: the values must
    # be the whole input gradient's columns. They are two BLAS products over the same terms
    # (a slice of W against the whole W), which OpenBLAS may sum in another order on another
    # CPU's kernels (Haswell kernels on an AMD EPYC differ in the last bits), so they are compared
    # to float32 rounding, and a wrong column (another column's gradient) is far outside that.
    rng = np.random.default_rng(5)
    net = MLP(23, (400, 300), 1, rng=rng)
    x = rng.standard_normal((256, 23)).astype(np.float32)
    gy = rng.standard_normal((256, 1)).astype(np.float32)
    net.forward(x)
    whole = net.backward(gy, param_grads=False, input_grad=True).copy()
    scale = float(np.abs(whole).max())
    for cols in (slice(17, None), slice(0, 5), slice(22, 23)):
        part = net.backward(gy, param_grads=False, input_grad=cols)
        assert part.shape == whole[:, cols].shape
        np.testing.assert_allclose(part, whole[:, cols], rtol=1e-5, atol=1e-6 * scale)
        # the neighbouring columns are not within that tolerance: the test can tell columns apart
        start = cols.start
        shifted = whole[:, start - 1 : start - 1 + part.shape[1]] if start else None
        if shifted is not None and shifted.shape == part.shape:
            assert not np.allclose(part, shifted, rtol=1e-5, atol=1e-6 * scale)
        assert not np.array_equal(part, np.zeros_like(part))
