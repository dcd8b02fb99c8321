#!/usr/bin/env python3
"""Floating-point work per step of a `step_cost` variant, counted from the instructions that
actually execute (docs/scaling.md, "What bounds the step and the batch").

    python3 scripts/fp-uops.py target/release/examples/step_cost plain [N]

Runs the binary twice under `valgrind --tool=callgrind --dump-instr=yes` (N and 2N steps),
takes the difference per step (so set-up is excluded), maps each executed address of the
binary itself to its instruction (`objdump -d`) and prints, per step (per plant-step for the
`batchK` variants):

- the executed instructions of the binary (libm calls are not included);
- the f64 lane-operations of the floating-point arithmetic (add, sub, mul, div, sqrt, min,
  max, compares, logic and blends on f64: a scalar `…sd` is 1, an `xmm` `…pd` 2, a `ymm`
  `…pd` 4), which is the arithmetic the step asks of the machine;
- the µops those instructions are on 128-bit FP units (Zen 1: a `ymm` op is two) and on
  256-bit units, and the fewest µops any packing of the same lane-operations needs there;
- the memory µops on 128-bit load/store paths (a `ymm` load or store is two): loads and
  stores of the stack and of the state, spills included.

Needs valgrind and binutils. Valgrind 3.19 does not decode every AVX2 encoding (e.g. the
register form of VEX `vmovq`, `c5 79 d6`): a binary that uses one stops with SIGILL and this
script says so.
"""
import collections
import re
import subprocess
import sys
import tempfile

ARITH = ("mul", "add", "sub", "div", "sqrt", "max", "min", "and", "or", "xor", "cmp", "blend")


def callgrind(binary, variant, n):
    with tempfile.NamedTemporaryFile(suffix=".cg") as f:
        r = subprocess.run(
            ["valgrind", "--tool=callgrind", "--dump-instr=yes", f"--callgrind-out-file={f.name}",
             binary, variant, str(n)],
            capture_output=True, text=True)
        if "Unrecognised instruction" in r.stderr:
            sys.exit(f"valgrind cannot decode an instruction of {binary}:\n"
                     + "\n".join(l for l in r.stderr.splitlines() if "at 0x" in l)[:400])
        if r.returncode != 0:
            sys.exit(r.stderr[-2000:])
        return counts(f.name, binary)


def counts(path, binary):
    """Executed instructions per address of `binary` itself (other objects skipped)."""
    c = collections.Counter()
    names, ob, addr, skip = {}, None, 0, False
    for line in open(path):
        line = line.rstrip()
        m = re.match(r"^(c?)ob=\((\d+)\)(?: (.*))?$", line)
        if m:  # objects are named at first mention, in an `ob=` or a `cob=` line
            if m.group(3):
                names[m.group(2)] = m.group(3)
            if not m.group(1):
                ob = names.get(m.group(2), "")
            continue
        if line.startswith("calls="):
            skip = True
            continue
        m = re.match(r"^(0x[0-9a-f]+|\+\d+|-\d+|\*)\s+(\S+\s+)?(\d+)$", line)
        if m:
            a = m.group(1)
            if a.startswith("0x"):
                addr = int(a, 16)
            elif a[0] in "+-":
                addr += int(a)
            if skip:  # the inclusive cost of a call, not an instruction
                skip = False
                continue
            if ob is not None and ob.endswith(binary.split("/")[-1]):
                c[addr] += int(m.group(3))
        else:
            skip = False
    return c


def main():
    binary, variant = sys.argv[1], sys.argv[2]
    n = int(sys.argv[3]) if len(sys.argv) > 3 else 10000
    lanes = int(variant[5:].split("-")[0]) if variant.startswith("batch") else 1
    ins = {}
    asm = subprocess.run(["objdump", "-d", "--no-show-raw-insn", binary], capture_output=True,
                         text=True).stdout
    for l in asm.splitlines():
        m = re.match(r"\s*([0-9a-f]+):\s+(\S+)\s*(.*)", l)
        if m:
            ins[int(m.group(1), 16)] = (m.group(2), m.group(3))
    c1, c2 = callgrind(binary, variant, n), callgrind(binary, variant, 2 * n)
    per = n * lanes
    total = lane_ops = sd = pdx = pdy = loads = stores = 0.0
    for a in set(c1) | set(c2):
        d = (c2.get(a, 0) - c1.get(a, 0)) / per
        if d <= 0 or a not in ins:
            continue
        total += d
        mn, ops = ins[a]
        if "(" in ops and not mn.startswith(("lea", "nop", "prefetch")):
            parts = re.split(r",(?![^(]*\))", ops)
            store = "(" in parts[-1] and not mn.startswith(
                ("cmp", "test", "vucomi", "ucomi", "vcmp", "push", "call", "j"))
            u = 2 if ("ymm" in ops and not mn.startswith(("vinsertf128", "vextractf128"))) else 1
            if store:
                stores += u * d
            else:
                loads += u * d
        m = mn[1:] if mn.startswith("v") else mn
        kind = re.search(r"(pd|sd)$", m)
        if not kind or not m.startswith(ARITH):
            continue
        if kind.group(1) == "sd":
            sd += d
            lane_ops += d
        elif "ymm" in ops:
            pdy += d
            lane_ops += 4 * d
        else:
            pdx += d
            lane_ops += 2 * d
    unit = "plant-step" if lanes > 1 else "step"
    print(f"{variant}: per {unit}")
    print(f"  instructions of the binary        {total:8.0f}")
    print(f"  f64 arithmetic: scalar {sd:.0f}, xmm {pdx:.0f}, ymm {pdy:.0f} instructions")
    print(f"  f64 lane-operations               {lane_ops:8.0f}")
    print(f"  FP µops, 128-bit units (Zen 1)    {sd + pdx + 2 * pdy:8.0f}"
          f"   (fewest for these lane-operations: {lane_ops / 2:.0f})")
    print(f"  FP µops, 256-bit units            {sd + pdx + pdy:8.0f}"
          f"   (fewest for these lane-operations: {lane_ops / 4:.0f})")
    print(f"  memory µops, 128-bit paths        {loads:8.0f} loads + {stores:.0f} stores")


if __name__ == "__main__":
    main()
