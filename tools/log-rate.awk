# The env steps per second of a `datnav train` log.csv between updates from
# and to (-v from=N -v to=M), its columns found by name in the header; prints
# "env_steps,seconds,steps_per_s". -v what=NAME names the run in messages.
# Used by tools/memory-speed.sh and tools/train-speed.sh.
NR == 1 {
  for (i = 1; i <= NF; ++i) col[$i] = i
  if (!col["update"] || !col["env_steps"] || !col["elapsed_s"]) {
    print what ": log.csv has no update, env_steps or elapsed_s column" > "/dev/stderr"
    bad = 1; exit 1
  }
  u = col["update"]; e = col["env_steps"]; t = col["elapsed_s"]; next
}
$u == from { s0 = $e; t0 = $t }
$u == to { s1 = $e; t1 = $t }
END {
  if (bad) exit 1
  if (t1 <= t0) { print what ": no rate in its log" > "/dev/stderr"; exit 1 }
  printf "%d,%.2f,%.1f\n", s1 - s0, t1 - t0, (s1 - s0) / (t1 - t0)
}
