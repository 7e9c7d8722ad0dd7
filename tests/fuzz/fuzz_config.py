#!/usr/bin/env python3
"""Mutation fuzzing of granlab's input readers (JSON configs, measured curve files).

    python3 tests/fuzz/fuzz_config.py BUILD/granlab SECONDS [SEED]

Takes the corpus (tests/fuzz/corpus/: scenes scene_*.json, campaigns campaign_*.json;
and the calibration tests/data/calibration/rolling.json with its curve files), mutates
it (bytes flipped, cut, repeated; values replaced by extremes, wrong types, deep
nesting; keys removed or repeated; CSV cells, rows and headers garbled) and runs
`granlab simulate|run|calibrate INPUT -o OUT --check` on each for SECONDS in all. Every
input must end in exit 0 (valid) or 2 (bad input, with a message): anything else (a
crash, a sanitizer report, an uncaught exception's exit 1, a hang past 20 s) is a
finding; its input is kept in a temporary folder named in the report and the script
exits 1. The same SEED gives the same inputs. CI runs it against the sanitizer build
(.ci/sanitize.sh).
"""
import json, os, random, shutil, subprocess, sys, tempfile, time

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.path.join(HERE, "..", "data", "calibration")
EXTREMES = [0, -1, 1, 1e308, -1e308, 1e-308, 4.9e-324, 2 ** 63, -(2 ** 63), 1e20, 0.5, "x", "", "\u00e9\u0000",
            [], {}, None, True, False, [1, 2, 3], {"a": 1}, "a" * 10000, [[[[[[[[[[]]]]]]]]]]]


def mutate_value(rng, v, depth=0):
    """A copy of v with one node replaced, removed or repeated."""
    if isinstance(v, dict) and v and rng.random() < 0.8:
        k = rng.choice(list(v))
        out = dict(v)
        r = rng.random()
        if r < 0.15:
            del out[k]
        elif r < 0.25:
            out[k + "_typo"] = out[k]
        else:
            out[k] = mutate_value(rng, v[k], depth + 1)
        return out
    if isinstance(v, list) and v and rng.random() < 0.8:
        i = rng.randrange(len(v))
        out = list(v)
        r = rng.random()
        if r < 0.15:
            del out[i]
        elif r < 0.25:
            out.append(out[i])
        else:
            out[i] = mutate_value(rng, v[i], depth + 1)
        return out
    return rng.choice(EXTREMES)


def mutate_text(rng, text):
    b = bytearray(text.encode("utf-8", "surrogatepass"))
    for _ in range(rng.randint(1, 4)):
        if not b:
            break
        i = rng.randrange(len(b))
        r = rng.random()
        if r < 0.3:
            b[i] = rng.randrange(256)
        elif r < 0.5:
            del b[i:i + rng.randint(1, 40)]
        elif r < 0.7:
            b[i:i] = b[i:i + rng.randint(1, 40)]
        elif r < 0.85:
            b[i:i] = rng.choice([b"{", b"}", b"[", b"]", b",", b":", b'"', b"1e999", b"-", b"\\u0000", b'"a": 1, "a": 2, '])
        else:
            b[i:i] = b"[" * rng.randint(50, 3000)
    return bytes(b)


def mutate_csv(rng, text):
    lines = text.split("\n")
    for _ in range(rng.randint(1, 3)):
        i = rng.randrange(len(lines))
        cells = lines[i].split(",")
        r = rng.random()
        if r < 0.4 and cells:
            cells[rng.randrange(len(cells))] = rng.choice(["", "x", "nan", "inf", "-1", "1e400", "0", "1e-300", "TMD", "#"])
        elif r < 0.55 and len(cells) > 1:
            del cells[rng.randrange(len(cells))]
        elif r < 0.7:
            lines.insert(i, lines[i])
        elif r < 0.8:
            del lines[i]
            continue
        else:
            cells = [c.replace("kPa", rng.choice(["psi", "MPa", "", "kpa"])) for c in cells]
        lines[i] = ",".join(cells)
    return "\n".join(lines).encode()


def main():
    granlab, seconds = os.path.abspath(sys.argv[1]), float(sys.argv[2])
    rng = random.Random(int(sys.argv[3]) if len(sys.argv) > 3 else 1)
    corpus = sorted(os.path.join(HERE, "corpus", f) for f in os.listdir(os.path.join(HERE, "corpus")))
    work = tempfile.mkdtemp(prefix="granlab_fuzz_")
    for f in ("rolling.json", "rolling.csv", "rolling_programme.csv", "model.json"):
        shutil.copy(os.path.join(DATA, f), work)
    texts = {f: open(f, encoding="utf-8").read() for f in corpus}
    cal = {f: open(os.path.join(DATA, f), encoding="utf-8").read() for f in ("rolling.json", "rolling.csv", "rolling_programme.csv")}
    tried = clean = 0
    findings = []
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        kind = rng.random()
        if kind < 0.75:
            src = rng.choice(corpus)
            command = "simulate" if os.path.basename(src).startswith("scene_") else "run"
            if rng.random() < 0.5:
                data = json.dumps(mutate_value(rng, json.loads(texts[src]))).encode()
            else:
                data = mutate_text(rng, texts[src])
            name = os.path.join(work, "input.json")
            with open(name, "wb") as f:
                f.write(data)
            args = [granlab, command, name, "-o", os.path.join(work, "out"), "--check"]
            keep = {"input.json": data}
        else:
            # the calibration: its JSON or one of its measured files garbled
            which = rng.choice(list(cal))
            data = (json.dumps(mutate_value(rng, json.loads(cal[which]))).encode() if which.endswith(".json")
                    else mutate_csv(rng, cal[which]))
            for f, t in cal.items():
                with open(os.path.join(work, f), "wb") as out:
                    out.write(data if f == which else t.encode())
            args = [granlab, "calibrate", os.path.join(work, "rolling.json"), "-o", os.path.join(work, "out"), "--check"]
            keep = {which: data}
        tried += 1
        try:
            p = subprocess.run(args, capture_output=True, timeout=20, cwd=work)
            rc, err = p.returncode, p.stderr.decode(errors="replace")
        except subprocess.TimeoutExpired:
            rc, err = "timeout", ""
        if rc in (0, 2) and "runtime error" not in err and "Sanitizer" not in err:
            clean += 1
            continue
        case = tempfile.mkdtemp(prefix="granlab_fuzz_finding_")
        for f, d in keep.items():
            with open(os.path.join(case, f), "wb") as out:
                out.write(d)
        findings.append((rc, args[1], case, err.strip().splitlines()[-1:] if err.strip() else []))
    shutil.rmtree(work, ignore_errors=True)
    print("fuzz: %d inputs in %.0f s, %d ended in exit 0 or 2, %d findings" % (tried, seconds, clean, len(findings)))
    for rc, cmd, case, last in findings[:20]:
        print("  exit %s (%s): %s %s" % (rc, cmd, case, last))
    sys.exit(1 if findings else 0)


if __name__ == "__main__":
    main()
