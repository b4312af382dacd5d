#!/usr/bin/python3
"""test_list_keys.py VPUMP_LBM CONFIGURATION_MD: the key table of docs/configuration.md is exactly
the output of `vpump_lbm --list-keys` (the schema), so the documentation cannot drift from the code."""
import subprocess
import sys

exe, doc = sys.argv[1], sys.argv[2]
out = subprocess.run([exe, "--list-keys"], capture_output=True, text=True, check=True).stdout
rows = [l for l in out.splitlines() if l.startswith("| `")]
assert len(rows) > 40, f"--list-keys printed only {len(rows)} keys"
text = open(doc, encoding="utf-8").read()
if out not in text:
    documented = {l for l in text.splitlines() if l.startswith("| `")}
    missing = [r for r in rows if r not in documented]
    stale = sorted(documented - set(rows))
    print(f"{doc} is not the output of {exe} --list-keys; regenerate it.")
    for r in missing: print("  missing or changed:", r)
    for r in stale: print("  stale:", r)
    sys.exit(1)
print(f"{len(rows)} keys, docs/configuration.md up to date")
