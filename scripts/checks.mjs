// The pass/fail tally of the project's node check scripts (lint-docker, tests/conformance):
// check(ok, message) prints "ok" or "FAIL" and counts, finish() prints the totals and exits
// non-zero if anything failed. `quiet`: print only the failures.
export function createChecks({ quiet = false } = {}) {
  let passed = 0;
  let failed = 0;
  const check = (ok, message) => {
    if (ok) ++passed;
    else ++failed;
    if (!ok || !quiet) console.log(`${ok ? 'ok  ' : 'FAIL'} ${message}`);
    return ok;
  };
  const finish = () => {
    console.log(`${passed} passed, ${failed} failed`);
    process.exit(failed ? 1 : 0);
  };
  return { check, finish };
}
