// InputSlab: a graph's block of inputs, 32-byte slots two to a cache line.
//
// Why: a compute reads its entity's inputs, one line each when every Input was its own
// heap object; allocated here in creation order, an entity's inputs (and its neighbours')
// share lines, which keeps a deep graph's tick inside L1 (docs/kernel.md). Chunks are
// aligned to their size, so that a slot finds its slab from the chunk's first bytes
// (operator delete has only the pointer). Configuration only (a graph is used by one
// thread at a time): nothing here runs in a tick.
#pragma once

#include <cstddef>
#include <vector>

namespace sotvsa {

class InputSlab {
public:
  static constexpr std::size_t kSlotBytes = 32;
  static constexpr std::size_t kChunkBytes = 4096;

  InputSlab() = default;
  InputSlab(const InputSlab&) = delete;
  InputSlab& operator=(const InputSlab&) = delete;
  // Every input must be gone (the graph destroys its entities first).
  ~InputSlab();

  void* allocate(std::size_t size);
  // Back to the slab that gave it (found from its chunk), for reuse by the next input.
  static void release(void* slot) noexcept;
  std::size_t live() const { return live_; }

private:
  struct ChunkHeader {
    InputSlab* owner;
  };
  // The header takes one line: the slots after it pair up on lines.
  static constexpr std::size_t kHeaderBytes = 64;
  struct FreeSlot {
    FreeSlot* next;
  };
  std::vector<void*> chunks_;
  FreeSlot* free_ = nullptr;  // released slots, most recent first
  std::byte* next_ = nullptr;  // the next never-used slot of the last chunk
  std::byte* end_ = nullptr;
  std::size_t live_ = 0;
};

}  // namespace sotvsa
