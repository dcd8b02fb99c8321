#!/usr/bin/env python3
"""Validates a `hydrohil test --junit` file against the shipped JUnit XSD (lxml) and reads
it with a real consumer (junitparser), checking the verdicts it reports.

usage: junit_check.py FILE.xml --expect-failed NAME ... [--expect-passed-count N]
"""
import argparse
import pathlib
import sys

from lxml import etree
import junitparser

ap = argparse.ArgumentParser()
ap.add_argument("xml")
ap.add_argument("--expect-failed", nargs="*", default=[])
ap.add_argument("--cases", type=int, required=True)
a = ap.parse_args()

xsd = etree.XMLSchema(etree.parse(str(pathlib.Path(__file__).with_name("junit.xsd"))))
doc = etree.parse(a.xml)
if not xsd.validate(doc):
    print("junit check: schema errors:", xsd.error_log, file=sys.stderr)
    sys.exit(1)

xml = junitparser.JUnitXml.fromfile(a.xml)
cases = [c for s in xml for c in s]
assert len(cases) == a.cases, f"{len(cases)} test cases, want {a.cases}"
failed = sorted(c.name for c in cases if not c.is_passed)
assert failed == sorted(a.expect_failed), f"failed {failed}, want {sorted(a.expect_failed)}"
for c in cases:
    for r in c.result:
        assert r.message, f"{c.name}: a result without a message"
print(f"junit check: {len(cases)} cases read by junitparser {junitparser.version}, failed: {failed}")
