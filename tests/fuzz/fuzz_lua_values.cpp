// Fuzz target: the Lua values a shell user hands to parameters, plugs and commands, through
// the conversion to kernel Values (to_value) and back (push_value).
//
// The input is a small program for a stack machine that builds Lua values with the C API
// (numbers, integers, booleans, strings with any bytes, tables with any keys, nested and
// sparse, userdata), so that every shape of table reaches the conversion, not only what
// a parser-level fuzzer would stumble on. Each value left on the stack is converted: it
// becomes a Value or a sotvsa::Error with a message; a Value pushed back and converted
// again is the same Value; its printed form (__tostring) works. Anything else is a finding.
#include "lua_values.hpp"

#include "sotvsa/kernel/error.hpp"

#include <lua.hpp>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

using namespace sotvsa;

namespace {

constexpr int kMaxStack = 32;
constexpr std::size_t kLuaMemoryLimit = 64u << 20;  // a program cannot ask Lua for more

struct Input {
  const std::uint8_t* p;
  std::size_t left;
  bool empty() const { return left == 0; }
  std::uint8_t byte() {
    if (!left) return 0;
    --left;
    return *p++;
  }
  std::uint64_t u64() {
    std::uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v = (v << 8) | byte();
    return v;
  }
};

// Lua's allocator with a ceiling, so a value cannot exhaust memory through Lua itself.
struct Budget {
  std::size_t used = 0;
};
void* limited_alloc(void* ud, void* ptr, std::size_t old_size, std::size_t new_size) {
  auto* b = static_cast<Budget*>(ud);
  if (!ptr) old_size = 0;
  if (new_size == 0) {
    std::free(ptr);
    b->used -= old_size;
    return nullptr;
  }
  if (new_size > old_size && b->used + (new_size - old_size) > kLuaMemoryLimit) return nullptr;
  void* q = std::realloc(ptr, new_size);
  if (q) b->used = b->used - old_size + new_size;
  return q;
}

// Bit for bit (NaNs included); memcmp is not given the null data of empty arrays.
bool same_doubles(const double* x, const double* y, Eigen::Index n) {
  return n == 0 || std::memcmp(x, y, sizeof(double) * static_cast<std::size_t>(n)) == 0;
}

bool same(const Value& a, const Value& b) {
  if (a.index() != b.index()) return false;
  if (const auto* x = std::get_if<double>(&a)) {
    const double y = std::get<double>(b);
    return same_doubles(x, &y, 1);
  }
  if (const auto* v = std::get_if<Eigen::VectorXd>(&a)) {
    const auto& w = std::get<Eigen::VectorXd>(b);
    return v->size() == w.size() && same_doubles(v->data(), w.data(), v->size());
  }
  if (const auto* m = std::get_if<Eigen::MatrixXd>(&a)) {
    const auto& w = std::get<Eigen::MatrixXd>(b);
    return m->rows() == w.rows() && m->cols() == w.cols() && same_doubles(m->data(), w.data(), m->size());
  }
  return a == b;
}

[[noreturn]] void violated(const char* what, const std::string& detail) {
  std::fprintf(stderr, "fuzz_lua_values: %s: %s\n", what, detail.c_str());
  std::abort();
}

// Builds values on L's stack from the input; never raises (every call is checked first).
void build(lua_State* L, Input& in) {
  while (!in.empty()) {
    const int top = lua_gettop(L);
    const std::uint8_t op = in.byte() % 12;
    const bool room = top < kMaxStack;
    const bool table_below = top >= 2 && lua_type(L, -2) == LUA_TTABLE;
    switch (op) {
      case 0: if (room) lua_pushinteger(L, static_cast<lua_Integer>(in.u64())); break;
      case 1: {
        const std::uint64_t bits = in.u64();
        double x;
        std::memcpy(&x, &bits, sizeof x);
        if (room) lua_pushnumber(L, x);
        break;
      }
      case 2: if (room) lua_pushnumber(L, static_cast<double>(static_cast<std::int8_t>(in.byte()))); break;
      case 3: if (room) lua_pushboolean(L, in.byte() & 1); break;
      case 4: {  // a string of any bytes, NULs included
        std::string s(in.byte() % 16, '\0');
        for (char& c : s) c = static_cast<char>(in.byte());
        if (room) lua_pushlstring(L, s.data(), s.size());
        break;
      }
      case 5: if (room) lua_createtable(L, 0, 0); break;
      case 6:  // t[i] = v for the next small index: arrays, rows
        if (table_below) {
          const lua_Integer i = static_cast<lua_Integer>(lua_rawlen(L, -2)) + 1;
          lua_rawseti(L, -2, i);
        }
        break;
      case 7:  // t[k] = v for any integer key: sparse tables, far borders
        if (table_below) lua_rawseti(L, -2, static_cast<lua_Integer>(in.u64()));
        break;
      case 8:  // t[2^k] = v: the keys whose border lua_rawlen finds by doubling
        if (table_below) lua_rawseti(L, -2, lua_Integer{1} << (in.byte() % 48));
        break;
      case 9:  // t.name = v
        if (table_below) lua_setfield(L, -2, "name");
        break;
      case 10:  // the same table twice, a table inside itself
        if (room && top > 0) lua_pushvalue(L, 1 + in.byte() % top);
        break;
      case 11: if (room) lua_newuserdatauv(L, 1 + in.byte() % 8, 0); break;
    }
  }
}

int check_all(lua_State* L) {
  const int n = lua_gettop(L);
  for (int i = 1; i <= n; ++i) {
    Value v;
    try {
      v = lua::to_value(L, i, "argument");
    } catch (const Error& e) {
      if (!*e.what()) violated("a refusal without a message", lua::lua_type_word(L, i));
      continue;
    }
    lua::push_value(L, v);
    Value again;
    try {
      again = lua::to_value(L, -1, "the same value");
    } catch (const Error& e) {
      violated("a converted value does not convert back", e.what());
    }
    if (!same(v, again)) violated("a value changed in a round trip", to_string(v) + " became " + to_string(again));
    if (lua_type(L, i) == LUA_TSTRING) {
      std::size_t len = 0;
      const char* s = lua_tolstring(L, i, &len);
      const std::string& got = std::get<std::string>(v);
      if (got.size() != len || std::memcmp(got.data(), s, len) != 0)
        violated("a string changed in conversion", std::to_string(len) + " bytes became " + std::to_string(got.size()));
    }
    luaL_tolstring(L, -1, nullptr);  // the printed form, through __tostring for arrays
    lua_pop(L, 2);
  }
  return 0;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Budget budget;
  lua_State* L = lua_newstate(limited_alloc, &budget);
  if (!L) return 0;
  Input in{data, size};
  build(L, in);
  // The checks run inside a protected call: an allocation failure of Lua is a Lua error,
  // which must not unwind through the C++ frames (they are the fuzzer's, not a guarded
  // binding's); with the limit above it reports the error instead.
  lua_pushcfunction(L, [](lua_State* S) -> int { return check_all(S); });
  lua_insert(L, 1);
  if (lua_pcall(L, lua_gettop(L) - 1, 0, 0) != LUA_OK) {
    const char* msg = lua_tostring(L, -1);
    if (!msg || std::strstr(msg, "not enough memory") == nullptr) violated("a Lua error while converting", msg ? msg : "?");
  }
  lua_close(L);
  return 0;
}
