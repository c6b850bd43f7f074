// Lookups by name in the kernel's lists (an entity's signals, parameters and commands, the
// graph's rate groups, the factory's classes): the first item of a name, and the names
// there are, for an error that says what the user can pick from.
//
//   return find_named(groups_, name, [](const auto& g) { return g->name(); });
//   "the groups are: " + list_names(groups_, [](const auto& g) { return g->name(); })
#pragma once

#include <memory>
#include <string>

namespace sotvsa::detail {

template <class T>
T* address_of(const std::unique_ptr<T>& item) {
  return item.get();
}
template <class T>
const T* address_of(const T& item) {
  return &item;
}

// The first item whose name_of(item) is `name`, or null.
template <class Items, class NameOf>
auto find_named(const Items& items, const std::string& name, NameOf name_of) -> decltype(address_of(*items.begin())) {
  for (const auto& item : items)
    if (name_of(item) == name) return address_of(item);
  return nullptr;
}

// "a, b, c", or "(none)".
template <class Items, class NameOf>
std::string list_names(const Items& items, NameOf name_of) {
  std::string s;
  for (const auto& item : items) s += (s.empty() ? "" : ", ") + name_of(item);
  return s.empty() ? "(none)" : s;
}

}  // namespace sotvsa::detail
