#include "input_slab.hpp"

#include "sotvsa/kernel/error.hpp"

#include <cstdint>
#include <new>
#include <string>

namespace sotvsa {

InputSlab::~InputSlab() {
  for (void* chunk : chunks_) ::operator delete(chunk, std::align_val_t{kChunkBytes});
}

void* InputSlab::allocate(std::size_t size) {
  if (size > kSlotBytes)
    throw Error("an input of " + std::to_string(size) + " bytes does not fit the graph's " +
                    std::to_string(kSlotBytes) + "-byte input slots",
                "graph", "derive inputs from Input<T> only (its size is fixed, signal.hpp)");
  ++live_;
  if (free_) {
    FreeSlot* slot = free_;
    free_ = slot->next;
    return slot;
  }
  if (next_ == end_) {
    chunks_.reserve(chunks_.size() + 1);  // before the chunk: nothing to undo if it throws
    auto* chunk = static_cast<std::byte*>(::operator new(kChunkBytes, std::align_val_t{kChunkBytes}));
    ::new (chunk) ChunkHeader{this};
    chunks_.push_back(chunk);
    next_ = chunk + kHeaderBytes;
    end_ = chunk + kChunkBytes;
  }
  void* slot = next_;
  next_ += kSlotBytes;
  return slot;
}

void InputSlab::release(void* slot) noexcept {
  if (!slot) return;
  const auto chunk = reinterpret_cast<std::uintptr_t>(slot) & ~(std::uintptr_t{kChunkBytes} - 1);
  InputSlab& slab = *reinterpret_cast<ChunkHeader*>(chunk)->owner;
  slab.free_ = ::new (slot) FreeSlot{slab.free_};
  --slab.live_;
}

}  // namespace sotvsa
