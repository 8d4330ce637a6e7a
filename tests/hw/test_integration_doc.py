"""docs/integration.md's Amaranth example, run as written: a user's design
that embeds the unit with wiring.connect, simulated against the golden
model with random back-pressure; the pixel coordinates in the user bits come
out with their own pixel."""

import random
import re

from amaranth.sim import Simulator

from cubispec.model.golden import output_codes
from util import ROOT


def _example():
    text = (ROOT / "docs" / "integration.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert len(blocks) == 1, "docs/integration.md should hold one Python example"
    namespace = {}
    exec(compile(blocks[0], "docs/integration.md", "exec"), namespace)
    return namespace["Highlight"]


def test_the_documented_design_runs_against_the_golden_model():
    Highlight = _example()
    dut = Highlight(str(ROOT / "scenes" / "user-bits.toml"))
    unit = dut.unit
    assert unit.user_bits == 20 and unit.has_rom
    rnd = random.Random(5)
    pixels = [(rnd.randrange(len(unit.rom)), rnd.randrange(unit.cfg.x.max_code + 1), rnd.randrange(1 << 20))
              for _ in range(400)]
    expected = output_codes(unit.cfg, unit.rom, [m for m, _, _ in pixels], [x for _, x, _ in pixels])
    got = []

    async def bench(ctx):
        sent = 0
        for _ in range(20 * len(pixels)):
            offer = sent < len(pixels) and rnd.random() < 0.9
            ctx.set(dut.pixels.valid, offer)
            if offer:
                m, x, user = pixels[sent]
                ctx.set(dut.pixels.payload, {"x": x, "material": m, "user": user})
            ready = rnd.random() < 0.6
            ctx.set(dut.shaded.ready, ready)
            if offer and ctx.get(dut.pixels.ready):
                sent += 1
            if ready and ctx.get(dut.shaded.valid):
                out = ctx.get(dut.shaded.payload)
                got.append((int(out.y), int(out.user)))
            await ctx.tick()
            if len(got) == len(pixels):
                break

    sim = Simulator(dut)
    sim.add_clock(1e-8)
    sim.add_testbench(bench)
    sim.run()
    assert got == [(int(y), user) for y, (_, _, user) in zip(expected, pixels)]
