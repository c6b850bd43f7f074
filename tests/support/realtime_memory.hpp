// Bringing in, before a test counts the page faults of a steady state, what a real-time
// deployment brings in before its own (docs/realtime.md, "Page faults"): a paced run
// mlockall()s the process, which maps every page of every mapping, and pre-faults its
// stack. A test that counts faults without doing so also counts the first execution of a
// code page (its own, a library's) or the first read of read-only data, and whether the
// kernel had already mapped that page (fault-around, when a neighbouring page faulted)
// depends on the page cache at that instant: the count then varies with the machine's
// load, not with the code under test.
//
//   m.g.run(100);                          // warm-up
//   sotvsa::test::map_like_a_realtime_run();
//   const long before = minor_faults_of_this_thread();  // then the counted ticks
//
// Outside the counted ticks: it faults pages in itself.
#pragma once

namespace sotvsa::test {

// Every page of the process's file-backed mappings (code, read-only data, of the program
// and of every library) mapped into its page tables, and the stack a tick may grow into
// (256 KiB, as the kernel's prefault_stack) touched. Returns the number of file-backed
// pages it went through.
long map_like_a_realtime_run();

}  // namespace sotvsa::test
