"""The compiled update (ppo.loss=compiled): the analytic update's epochs in one numba call."""

import copy
import math
import time

import numpy as np
import pytest
import torch

from agents.training.analytic_update import AnalyticUpdate
from agents.training.checkpoint import load_checkpoint
from agents.training.compiled_update import CompiledUpdate, tanh_into
from agents.training.config import load_config
from agents.training.loop import train
from agents.training.ppo_loss import LeanClipPPOLoss
from tests.test_analytic_update import NETWORK_SHAPES, _batch, _inputs, _loss, _networks
from tests.test_ppo import TINY


def test_its_tanh_is_within_three_ulp_of_tanh_in_float64():
  rng = np.random.default_rng(0)
  x = np.concatenate([np.linspace(-20, 20, 2_000_001), rng.normal(0, 3, 1_000_000),
                      np.geomspace(1e-8, 20, 100_000), -np.geomspace(1e-8, 20, 100_000),
                      [0.0, 0.29999998, 0.3, 0.30000001, 9.0, 88.0, -88.0, 1e30, -1e30]])
  x = x.astype(np.float32)
  out = np.empty_like(x)
  tanh_into(x, out, np.empty(x.size, dtype=np.int32))
  exact = np.tanh(x.astype(np.float64))
  ulps = np.abs(out - exact) / np.spacing(np.abs(exact).astype(np.float32))
  assert ulps.max() < 3.0
  assert out[-9] == 0.0 and out[-4] == 1.0 and out[-1] == -1.0
  assert np.all(np.abs(out) <= 1.0)
  # numpy's own float32 tanh, for scale: about 1.4 ulp
  assert (np.abs(np.tanh(x) - exact) / np.spacing(np.abs(exact).astype(np.float32))).max() < 3.0


@pytest.mark.parametrize("normalize", [True, False])
@pytest.mark.parametrize("hidden, activation, critic_hidden",
                         [shape + (None,) for shape in NETWORK_SHAPES]
                         + [((64, 64), "tanh", (128, 128))])  # a wider critic (network.critic_hidden)
def test_its_losses_and_gradients_are_the_analytic_updates(normalize, hidden, activation,
                                                            critic_hidden):
  actor, critic = _networks(hidden, activation, critic_hidden=critic_hidden)
  data = _batch(actor)
  loss = _loss(actor, critic, normalize)
  analytic, compiled = AnalyticUpdate(loss), CompiledUpdate(loss)
  columns = _inputs(analytic, data)
  with torch.no_grad():
    want = analytic.losses_and_gradients(*columns)
  got = compiled.losses_and_gradients(*columns)
  assert want[0].item() != 0.0 and want[1].item() > 0.0
  torch.testing.assert_close(got[0], want[0], rtol=1e-5, atol=1e-6)
  torch.testing.assert_close(got[1], want[1], rtol=1e-5, atol=1e-6)
  for parameter in loss.parameters():
    # float32 sums over the batch in another order (numba's loops against
    # torch's SIMD kernels): an entry near zero moves by about 1e-6 between
    # CPUs (1.2e-6, 7.6e-4 of that entry, with torch and numba held to
    # baseline x86-64, make test-other-cpu); a wrong gradient is off by the
    # gradient's own size, so the bound is 1e-4 of the largest entry.
    want_gradient = want[2][id(parameter)]
    torch.testing.assert_close(got[2][id(parameter)], want_gradient, rtol=1e-4,
                               atol=max(1e-6, 1e-4 * want_gradient.abs().max().item()))


def test_no_gradient_reaches_a_scale_held_at_its_floor():
  actor, critic = _networks()
  loss = _loss(actor, critic)
  scale = loss.policy_network[2]
  with torch.no_grad():
    scale.state_independent_scale[1] = math.log(scale.scale_lb) - 1.0
  data = _batch(actor)
  analytic, compiled = AnalyticUpdate(loss), CompiledUpdate(loss)
  with torch.no_grad():
    # That action drawn again around the current mean at the floor's scale,
    # and the batch's log-probabilities those of the current weights, so that
    # the ratios neither vanish nor round away.
    loc, _ = loss.policy_network(data["observation"])
    torch.manual_seed(1)
    preimage = loc[:, 1] + scale.scale_lb * torch.randn(loc.shape[0])
    data["action"][:, 1] = (analytic._middle + analytic._half_range * preimage.tanh().unsqueeze(-1)
                            )[:, 1]
    x, _ = analytic.normalized(data["observation"])
    data["action_log_prob"] = analytic.log_prob(x, *analytic.preimage(data["action"]))
  columns = _inputs(analytic, data)
  with torch.no_grad():
    want = analytic.losses_and_gradients(*columns)
  got = compiled.losses_and_gradients(*columns)
  assert scale.state_independent_scale[1].exp() < scale.scale_lb
  log_std_gradient = got[2][id(scale.state_independent_scale)]
  assert log_std_gradient[1] == 0.0 == want[2][id(scale.state_independent_scale)][1]
  # The other actions' scales get the analytic update's gradient. (The rest
  # is ill-conditioned here: offsets of 1e-4 from a mean of order 1, so
  # float32 round-off in the mean moves them by parts in a thousand, and by
  # how much depends on the CPU's kernels: up to 2.2e-3 measured on an AMD
  # EPYC, under 1e-3 on the machine before. A wrong gradient is off by
  # order 1.)
  others = [0, 2, 3, 4, 5]
  torch.testing.assert_close(log_std_gradient[others],
                             want[2][id(scale.state_independent_scale)][others], rtol=1e-2,
                             atol=1e-6)
  assert log_std_gradient[others].abs().min() > 0.0


def _update(kind, actor, critic, data, updates=1):
  actor, critic = copy.deepcopy(actor), copy.deepcopy(critic)
  loss = _loss(actor, critic)
  optimizer = torch.optim.Adam(loss.parameters(), lr=3e-4, fused=True)
  torch.manual_seed(3)
  histories = []
  for kind_k in ([kind] * updates if isinstance(kind, str) else kind):
    update = {"analytic": AnalyticUpdate, "compiled": CompiledUpdate}[kind_k](loss)
    histories.append(update.run(optimizer, data.clone(), 2, 100, 0.5))
  return loss, optimizer, histories, torch.get_rng_state()


def test_a_whole_update_leaves_the_analytic_updates_weights_and_adam_state():
  actor, critic = _networks()
  data = _batch(actor)
  want, got = (_update(kind, actor, critic, data)
               for kind in ("analytic", "compiled"))
  assert torch.equal(want[3], got[3])  # the same minibatch draws
  assert len(got[2][0]) == 10
  torch.testing.assert_close(torch.tensor(got[2][0]), torch.tensor(want[2][0]), rtol=1e-4,
                             atol=1e-6)
  moved = max((a - b).abs().max().item() for a, b in zip(want[0].parameters(),
                                                          actor.parameters()))
  assert moved > 1e-4
  for a, b in zip(want[0].parameters(), got[0].parameters()):
    torch.testing.assert_close(b, a, rtol=1e-4, atol=1e-6)
  want_state, got_state = want[1].state_dict()["state"], got[1].state_dict()["state"]
  assert want_state.keys() == got_state.keys()
  for key, state in want_state.items():
    assert got_state[key]["step"].item() == state["step"].item() == 10
    torch.testing.assert_close(got_state[key]["exp_avg"], state["exp_avg"], rtol=1e-4, atol=1e-7)
    torch.testing.assert_close(got_state[key]["exp_avg_sq"], state["exp_avg_sq"], rtol=1e-4,
                               atol=1e-9)


def test_torchs_adam_carries_on_from_the_state_it_leaves():
  # An update in torch after a compiled one is two torch updates: the
  # moments and step count it leaves are Adam's own.
  actor, critic = _networks()
  data = _batch(actor)
  want = _update(["analytic", "analytic"], actor, critic, data)
  got = _update(["compiled", "analytic"], actor, critic, data)
  for a, b in zip(want[0].parameters(), got[0].parameters()):
    torch.testing.assert_close(b, a, rtol=1e-4, atol=1e-6)
  assert all(state["step"].item() == 20 for state in got[1].state_dict()["state"].values())


def test_no_blas_thread_spins_on_after_the_update():
  # A BLAS pool left spinning after the update takes CPU from the collector's
  # workers (0.1 s of CPU after every update without the one-thread limit).
  actor, critic = _networks()
  data = _batch(actor)
  loss = _loss(actor, critic)
  update = CompiledUpdate(loss)
  optimizer = torch.optim.Adam(loss.parameters(), lr=3e-4, fused=True)
  update.run(optimizer, data, 2, 100, 0.5)  # compiled or loaded from the cache
  for _ in range(2):  # minibatches of 500: matrix products that OpenBLAS splits over threads
    update.run(optimizer, data, 10, 500, 0.5)
    before = time.process_time()
    time.sleep(0.3)
    assert time.process_time() - before < 0.03


def test_another_optimiser_is_refused():
  actor, critic = _networks()
  loss = _loss(actor, critic)
  with pytest.raises(TypeError, match="implements Adam"):
    CompiledUpdate(loss).run(torch.optim.SGD(loss.parameters(), lr=0.1), _batch(actor), 1, 100,
                             0.5)
  with pytest.raises(TypeError, match="plain Adam"):
    CompiledUpdate(loss).run(torch.optim.Adam(loss.parameters(), weight_decay=0.1),
                             _batch(actor), 1, 100, 0.5)
  with pytest.raises(ValueError, match="no entropy bonus"):
    CompiledUpdate(LeanClipPPOLoss(actor, critic, entropy_coeff=0.01))


def test_a_run_trains_with_it_as_with_clip_ppo_loss(tmp_path):
  # ppo.loss=compiled (the default) against ppo.loss=torchrl (ClipPPOLoss
  # itself): the same run, within float32 round-off over a few updates.
  weights = {}
  for kind in ("torchrl", "compiled"):
    out = tmp_path / kind
    train(load_config(overrides=TINY + [f"ppo.loss={kind}", "collector.total_frames=400",
                                        f"logging.output_dir={out}"]),
          progress=False)
    weights[kind] = load_checkpoint(out / "checkpoint.pt")
  for key, want in weights["torchrl"]["actor"].items():
    torch.testing.assert_close(weights["compiled"]["actor"][key], want, rtol=1e-3, atol=1e-4,
                               msg=key)
  assert weights["compiled"]["iteration"] == weights["torchrl"]["iteration"] > 1
