#!/usr/bin/python3
"""docs/validation.md holds, word for word, every table and caption that
scripts/validation-tables prints from the run summaries committed under
docs/data: the document says what the committed data say.

Usage: test_validation_tables.py VALIDATION_TABLES DOC SCRATCH

Asserted: --check passes on DOC; it fails (exit 1, naming the study) on a copy
with one figure of the Fig. 7 table changed; --update on a copy whose fig7
region is emptied gives DOC back byte for byte (the regions of the studies
not run, as convergence, kept as they are).
"""
import os
import shutil
import subprocess
import sys

script, doc, scratch = sys.argv[1:4]
shutil.rmtree(scratch, ignore_errors=True)
os.makedirs(scratch)
p = subprocess.run(["/usr/bin/python3", script, "--check", doc], stderr=subprocess.PIPE, text=True)
assert p.returncode == 0, "docs/validation.md differs from scripts/validation-tables' output (rerun it with " \
                          "--update, or paste the tables): " + p.stderr

with open(doc) as f:
    text = f.read()
begin, end = "<!-- validation-tables fig7 -->", "<!-- /validation-tables -->"
i = text.index(begin) + len(begin)
j = text.index(end, i)
region = text[i:j]
row = next(line for line in region.splitlines() if line.startswith("| 0.05 |"))
changed = os.path.join(scratch, "changed.md")
with open(changed, "w") as f:
    f.write(text.replace(row, row.replace("| 0.05 |", "| 0.050 |"), 1))
p = subprocess.run(["/usr/bin/python3", script, "--check", changed], stderr=subprocess.PIPE, text=True)
assert p.returncode == 1 and "fig7" in p.stderr, (p.returncode, p.stderr)

emptied = os.path.join(scratch, "emptied.md")
with open(emptied, "w") as f:
    f.write(text[:i] + "\n" + text[j:])
p = subprocess.run(["/usr/bin/python3", script, "fig7", "--update", emptied], stderr=subprocess.PIPE, text=True)
assert p.returncode == 0, p.stderr
with open(emptied) as f:
    assert f.read() == text, "--update did not restore the fig7 region"
print("validation tables: ok")
