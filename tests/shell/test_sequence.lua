-- scripts/sequence.lua: a table of phases becomes a Sequencer run inside the tick; each
-- phase starts at the tick its declaration says, whatever the chunks the run goes in,
-- and bad declarations fail with what, where and what to do. Run from the source root.
load_plugin("std")
dt(1e-3)
local sequence = dofile("scripts/sequence.lua")

local function build(name)
  local up = new("Step", name .. "_up", {start = 0.030})      -- a "contact" at 30 ms
  local k = new("Gain", name .. "_k", {k = 1})
  plug(up.out, k.u)
  sink(k.out)
  local path = new("HermiteSegment", name .. "_path")
  path:segment({0, 0}, {0, 0}, {0, 0}, {0, 0}, 0, 1)
  local hold = new("Gain", name .. "_hold")
  hold.u = {0, 0}
  local seq = sequence.new(name, {
    {"stand", after = 0.010},
    {"move", entry = {{k, "k", 2}, {set_from = {hold, "u", path.p}},
                      {call = {path, "segment_from", sequence.fill({5, 0}, {1, up.out, 0}), {0, 0}, {1, 1}, {0, 0},
                               sequence.time(0), sequence.time(0.1)}}},
     exits = {{when = k.out, element = 0, op = ">", value = 1, min = 0.005, to = "land"}, {after = 0.5, to = "land"}}},
    {"land", entry = {{k, "k", 3}}},
  })
  return seq, path, hold
end

-- One run, and the same in 1-tick chunks: the same entries.
local seq = build("a")
run{seconds = 0.05}
local e = sequence.entered(seq)
assert(e.stand == 0 and e.move == 10, string.format("stand %s, move %s", tostring(e.stand), tostring(e.move)))
assert(e.land == 31, "the contact at tick 30 ends move, land from tick 31: got " .. tostring(e.land))
assert(seq:current() == "land" and seq.done(now()), "land is final")
assert(seq:phase_name(seq.phase(now())) == "land")
local p0 = E.a_path.p0
assert(p0[1] == 5 and p0[2] == 0, "the segment starts at {5, up.out[0] at tick 9}: " .. tostring(p0))
assert(math.abs(E.a_path.t0 - 0.010) < 1e-15, "t0 is the time of move's first tick")
assert(seq:targets() == "a_k a_hold a_path", seq:targets())
print(seq:describe())

-- Determinism: a second graph, stepped one tick at a time, enters at the same ticks.
local t0 = now()
local seq_b = build("b")
for _ = 1, 50 do run{ticks = 1} end
local eb = sequence.entered(seq_b)
assert(eb.stand - t0 == 0 and eb.move - t0 == 10, "chunked: stand " .. eb.stand - t0 .. ", move " .. eb.move - t0)
-- b's step is up (30 ms is past) from move's first tick on: move ends after its minimum, 5 ticks
assert(eb.land - t0 == 15, "b's move lasts its minimum: " .. eb.land - t0)

-- Bad declarations: what, where, what to do.
local function fails(fn, want)
  local ok, err = pcall(fn)
  assert(not ok, "expected an error with: " .. want)
  assert(tostring(err):find(want, 1, true), "error '" .. tostring(err) .. "' lacks '" .. want .. "'")
end
fails(function() sequence.new("c", {{"x", entry = {{"nobody", "k", 1}}}}) end, "no entity named 'nobody'")
fails(function() sequence.new("d", {{"x", entry = {{E.a_k, "kk", 1}}}}) end, "has no parameter or input 'kk'")
fails(function() sequence.new("e", {{"x", entry = {{E.a_k, "k", true}}}}) end, "parameter a_k.k is a double, got a bool")
fails(function() sequence.new("f", {{"x", exits = {{when = E.a_k.out, op = ">"}}}}) end, "give element = i")
fails(function() sequence.new("g", {{"x", entry = {{plug = {E.a_k.out, E.a_k.u}}}}}) end, "would close a cycle")
fails(function() sequence.new("h", {{"x", entry = {{call = {E.a_path, "segment", true}}}}}) end,
      "argument 'p0' must be a vector, got a bool")
print("sequence: phases at exact ticks, the same in chunks, clear errors")
