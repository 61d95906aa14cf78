// A restricted unpickler for the dict of arrays np.save writes as an object array (MDM's
// results.npy). It interprets the pickle opcodes NumPy's pickles use and builds values
// itself: nothing in the file is ever called or imported, and any global but NumPy's
// array and dtype constructors is refused, named.
#include <mtk/error.hpp>
#include <mtk/npy.hpp>

#include "npy_detail.hpp"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <deque>
#include <unordered_map>

namespace mtk::npy {

namespace {

// Values live in one arena and refer to each other by index: no ownership graph, so a
// hostile file's deep nesting cannot overflow the stack when it is freed.
struct Value {
  enum class Kind { none, boolean, integer, real, bytes, text, tuple, list, dict, global, array, dtype, scalar_maker } kind = Kind::none;
  double number = 0;
  std::string text;                // text, a global's "module name", an array's or a dtype's descr
  std::string_view bytes;          // bytes (where they are in the file) and a numeric array's data
  std::vector<std::size_t> items;  // tuple, list; a dict's keys and values, alternating; an object array's items
  std::vector<std::size_t> shape;  // array
  bool built = false;              // an array or dtype whose state BUILD has set
};

class Unpickler {
 public:
  Unpickler(std::string_view bytes, std::string source, double budget_bytes)
      : in_(bytes), source_(std::move(source)), max_values_(static_cast<std::size_t>(std::max(0.0, budget_bytes) / (4 * sizeof(Value)))) {}

  std::size_t run() {
    for (;;) {
      const auto op = static_cast<unsigned char>(take(1)[0]);
      switch (op) {
        case 0x80:
          take(1);
          break;  // PROTO
        case 0x95:
          take(8);
          break;  // FRAME
        case '(':
          marks_.push_back(stack_.size());
          break;
        case '.':
          return pop();  // STOP
        case 'N':
          push(make(Value::Kind::none));
          break;
        case 0x88:
          push(number(Value::Kind::boolean, 1));
          break;
        case 0x89:
          push(number(Value::Kind::boolean, 0));
          break;
        case 'K':
          push(number(Value::Kind::integer, static_cast<double>(unsigned_int(1))));
          break;
        case 'M':
          push(number(Value::Kind::integer, static_cast<double>(unsigned_int(2))));
          break;
        case 'J':
          push(number(Value::Kind::integer, static_cast<double>(static_cast<std::int32_t>(unsigned_int(4)))));
          break;
        case 0x8a: {  // LONG1: a little-endian two's complement of n bytes
          const std::size_t n = unsigned_int(1);
          if (n > 8) fail("an integer of " + std::to_string(n) + " bytes");
          push(number(Value::Kind::integer, static_cast<double>(detail::little_signed(take(n).data(), static_cast<int>(n)))));
          break;
        }
        case 'G': {  // BINFLOAT, big-endian
          const std::string_view b = take(8);
          char little[8];
          for (int k = 0; k < 8; ++k) little[k] = b[static_cast<std::size_t>(7 - k)];
          double v;
          std::memcpy(&v, little, 8);
          push(number(Value::Kind::real, v));
          break;
        }
        case 'C':
          push(string(Value::Kind::bytes, take(unsigned_int(1))));
          break;
        case 'B':
          push(string(Value::Kind::bytes, take(unsigned_int(4))));
          break;
        case 0x8e:
          push(string(Value::Kind::bytes, take(unsigned_int(8))));
          break;
        case 0x8c:
          push(string(Value::Kind::text, take(unsigned_int(1))));
          break;
        case 'X':
          push(string(Value::Kind::text, take(unsigned_int(4))));
          break;
        case 0x8d:
          push(string(Value::Kind::text, take(unsigned_int(8))));
          break;
        case ')':
          push(make(Value::Kind::tuple));
          break;
        case 0x85:
          tuple_of(1);
          break;
        case 0x86:
          tuple_of(2);
          break;
        case 0x87:
          tuple_of(3);
          break;
        case 't':
          tuple_of(stack_.size() - pop_mark());
          break;
        case ']':
          push(make(Value::Kind::list));
          break;
        case '}':
          push(make(Value::Kind::dict));
          break;
        case 'a': {  // APPEND
          const std::size_t item = pop();
          container(top(), Value::Kind::list).items.push_back(item);
          break;
        }
        case 'e': {  // APPENDS
          const std::size_t mark = pop_mark();
          if (mark == 0) fail("APPENDS with no list under its items");
          Value& list = container(stack_[mark - 1], Value::Kind::list);
          list.items.insert(list.items.end(), stack_.begin() + static_cast<std::ptrdiff_t>(mark), stack_.end());
          stack_.resize(mark);
          break;
        }
        case 's': {  // SETITEM
          const std::size_t value = pop(), key = pop();
          Value& dict = container(top(), Value::Kind::dict);
          dict.items.push_back(key), dict.items.push_back(value);
          break;
        }
        case 'u': {  // SETITEMS
          const std::size_t mark = pop_mark();
          if (mark == 0 || (stack_.size() - mark) % 2 != 0) fail("SETITEMS without a dict or with an odd count");
          Value& dict = container(stack_[mark - 1], Value::Kind::dict);
          dict.items.insert(dict.items.end(), stack_.begin() + static_cast<std::ptrdiff_t>(mark), stack_.end());
          stack_.resize(mark);
          break;
        }
        case 'c': {  // GLOBAL "module\nname\n"
          const std::string module = line(), name = line();
          push(global(module, name));
          break;
        }
        case 0x93: {  // STACK_GLOBAL
          const std::size_t name = pop(), module = pop();
          if (at(name).kind != Value::Kind::text || at(module).kind != Value::Kind::text) fail("STACK_GLOBAL of something not text");
          push(global(at(module).text, at(name).text));
          break;
        }
        case 'q':
          memo(unsigned_int(1));
          break;
        case 'r':
          memo(unsigned_int(4));
          break;
        case 0x94:
          memo(memo_.size());
          break;
        case 'h':
          push(recall(unsigned_int(1)));
          break;
        case 'j':
          push(recall(unsigned_int(4)));
          break;
        case 'R':
          reduce();
          break;
        case 'b':
          build();
          break;
        default: {
          char text[8];
          std::snprintf(text, sizeof text, "0x%02x", op);
          fail(std::string("pickle opcode ") + text + ", which NumPy's pickles of arrays do not use");
        }
      }
    }
  }

  const Value& at(std::size_t index) const { return arena_[index]; }

  [[noreturn]] void fail(const std::string& why) const {
    throw Error(ErrorCode::bad_input, "the pickled object: " + why + " (at byte " + std::to_string(position_) + " of the pickle)",
                SourceLocation{source_, 0, 0});
  }

 private:
  std::string_view take(std::size_t n) {
    if (n > in_.size() - position_) fail("the pickle is cut short");
    const std::string_view out = in_.substr(position_, n);
    position_ += n;
    return out;
  }
  std::uint64_t unsigned_int(std::size_t bytes) { return detail::little(take(bytes).data(), static_cast<int>(bytes)); }
  std::string line() {
    const std::size_t end = in_.find('\n', position_);
    if (end == std::string_view::npos || end - position_ > 256) fail("a GLOBAL name is not a short line");
    std::string out(in_.substr(position_, end - position_));
    position_ = end + 1;
    return out;
  }
  std::size_t make(Value::Kind kind) {
    if (arena_.size() >= max_values_) fail("more values than the memory budget holds; raise it with --opt max_memory=MB");
    arena_.emplace_back().kind = kind;
    return arena_.size() - 1;
  }
  std::size_t number(Value::Kind kind, double v) {
    const std::size_t k = make(kind);
    arena_[k].number = v;
    return k;
  }
  std::size_t string(Value::Kind kind, std::string_view bytes) {
    const std::size_t k = make(kind);
    if (kind == Value::Kind::bytes)
      arena_[k].bytes = bytes;
    else
      arena_[k].text = std::string(bytes);
    return k;
  }
  void push(std::size_t k) {
    if (stack_.size() > (1u << 20)) fail("more than a million values on the stack");
    stack_.push_back(k);
  }
  std::size_t pop() {
    if (stack_.empty() || (!marks_.empty() && stack_.size() <= marks_.back())) fail("an opcode takes a value the stack does not hold");
    const std::size_t k = stack_.back();
    stack_.pop_back();
    return k;
  }
  std::size_t top() {
    if (stack_.empty()) fail("an opcode needs a value the stack does not hold");
    return stack_.back();
  }
  std::size_t pop_mark() {
    if (marks_.empty()) fail("an opcode needs a MARK there is none of");
    const std::size_t mark = marks_.back();
    marks_.pop_back();
    return mark;
  }
  Value& container(std::size_t k, Value::Kind kind) {
    if (arena_[k].kind != kind)
      fail(kind == Value::Kind::list ? "items appended to something not a list" : "items set on something not a dict");
    return arena_[k];
  }
  void tuple_of(std::size_t n) {
    if (n > stack_.size() || (!marks_.empty() && stack_.size() - n < marks_.back() && n <= 3))
      fail("a tuple of more values than the stack holds");
    const std::size_t t = make(Value::Kind::tuple);
    arena_[t].items.assign(stack_.end() - static_cast<std::ptrdiff_t>(n), stack_.end());
    stack_.resize(stack_.size() - n);
    push(t);
  }
  void memo(std::size_t index) {
    if (memo_.size() > (1u << 22)) fail("more than four million memo entries");
    memo_[index] = top();
  }
  std::size_t recall(std::size_t index) {
    const auto it = memo_.find(index);
    if (it == memo_.end()) fail("a memo entry recalled before it was stored");
    return it->second;
  }
  std::size_t global(const std::string& module, const std::string& name) {
    const bool numpy_core = module == "numpy.core.multiarray" || module == "numpy._core.multiarray";
    Value::Kind kind;
    if (numpy_core && name == "_reconstruct")
      kind = Value::Kind::array;
    else if (numpy_core && name == "scalar")
      kind = Value::Kind::scalar_maker;
    else if (module == "numpy" && (name == "ndarray" || name == "dtype"))
      kind = name == "dtype" ? Value::Kind::dtype : Value::Kind::global;
    else
      fail("the pickle names " + module + "." + name +
           "; mtk builds only NumPy arrays and plain Python values from a pickle and calls nothing else");
    const std::size_t k = make(Value::Kind::global);
    arena_[k].text = module + "." + name;
    arena_[k].number = static_cast<double>(static_cast<int>(kind));
    return k;
  }
  void reduce() {
    const std::size_t args = pop(), callable = pop();
    if (arena_[callable].kind != Value::Kind::global || arena_[args].kind != Value::Kind::tuple)
      fail("REDUCE of something not a NumPy constructor");
    const auto kind = static_cast<Value::Kind>(static_cast<int>(arena_[callable].number));
    if (kind == Value::Kind::array) {
      push(make(Value::Kind::array));  // its shape, dtype and data come with BUILD
    } else if (kind == Value::Kind::dtype) {
      // numpy.dtype("f4", False, True): the type code; the byte order comes with BUILD.
      if (arena_[args].items.empty() || arena_[arena_[args].items[0]].kind != Value::Kind::text) fail("a dtype without a type code");
      const std::size_t d = make(Value::Kind::dtype);
      arena_[d].text = arena_[arena_[args].items[0]].text;
      push(d);
    } else if (kind == Value::Kind::scalar_maker) {
      // numpy.core.multiarray.scalar(dtype, bytes): one number, as np.float64(1.5) pickles.
      const auto& items = arena_[args].items;
      if (items.size() != 2 || arena_[items[0]].kind != Value::Kind::dtype || arena_[items[1]].kind != Value::Kind::bytes)
        fail("a NumPy scalar without its dtype and bytes");
      const Array one = detail::decode(descr(items[0]), {}, arena_[items[1]].bytes, source_, 1e6);
      if (one.numbers.size() != 1) fail("a NumPy scalar that is not a number");
      push(number(Value::Kind::real, one.numbers[0]));
    } else {
      fail("REDUCE of " + arena_[callable].text);
    }
  }
  // A dtype's descr: its byte order (from BUILD) and its type code ("<f4", "|b1", "<U14").
  std::string descr(std::size_t dtype) const {
    const Value& d = arena_[dtype];
    const std::string order = d.built && !d.items.empty() ? arena_[d.items[0]].text : std::string("|");
    return (order.empty() ? std::string("|") : order) + d.text;
  }
  void build() {
    const std::size_t state = pop();
    Value& target = arena_[top()];
    const Value& s = arena_[state];
    if (s.kind != Value::Kind::tuple) fail("BUILD with a state that is not a tuple");
    if (target.kind == Value::Kind::dtype) {
      // (version, byte order, ...)
      if (s.items.size() < 2 || arena_[s.items[1]].kind != Value::Kind::text) fail("a dtype state without a byte order");
      target.items = {s.items[1]};
      target.built = true;
    } else if (target.kind == Value::Kind::array) {
      // (version, shape, dtype, Fortran order, data)
      if (s.items.size() != 5) fail("an array state of " + std::to_string(s.items.size()) + " items, not 5");
      const Value& shape = arena_[s.items[1]];
      const std::size_t dtype = s.items[2];
      if (shape.kind != Value::Kind::tuple || arena_[dtype].kind != Value::Kind::dtype) fail("an array state without a shape and a dtype");
      target.shape.clear();
      for (std::size_t n : shape.items) {
        if (arena_[n].kind != Value::Kind::integer || arena_[n].number < 0) fail("an array shape that is not whole numbers");
        target.shape.push_back(static_cast<std::size_t>(arena_[n].number));
      }
      if (arena_[s.items[3]].number != 0) fail("an array in Fortran order");
      target.text = descr(dtype);
      const Value& data = arena_[s.items[4]];
      if (target.text.find('O') != std::string::npos) {
        if (data.kind != Value::Kind::list) fail("an object array whose items are not a list");
        target.items = data.items;
      } else {
        if (data.kind != Value::Kind::bytes) fail("an array whose data are not bytes");
        target.bytes = data.bytes;
      }
      target.built = true;
    } else {
      fail("BUILD of something not a NumPy array or dtype");
    }
  }

  std::string_view in_;
  std::string source_;
  std::size_t position_ = 0, max_values_;
  std::deque<Value> arena_;  // stable references while it grows
  std::vector<std::size_t> stack_, marks_;
  std::unordered_map<std::size_t, std::size_t> memo_;
};

}  // namespace

const Array* PickledDict::array(const std::string& key) const {
  for (const auto& [k, a] : arrays)
    if (k == key) return &a;
  return nullptr;
}

const std::vector<std::string>* PickledDict::text(const std::string& key) const {
  for (const auto& [k, t] : texts)
    if (k == key) return &t;
  return nullptr;
}

PickledDict read_pickled_dict(std::string_view bytes, const std::string& source, double budget_bytes) {
  const detail::Header header = detail::parse_header(bytes, source);
  if (header.descr.find('O') == std::string::npos)
    throw Error(ErrorCode::bad_input, "the .npy holds no Python objects", SourceLocation{source, 0, 0});
  Unpickler pickle(bytes.substr(header.data), source, budget_bytes);
  std::size_t result = pickle.run();
  // np.save of a dict: a 0-d object array holding it (or a 1-element one).
  const Value& outer = pickle.at(result);
  if (outer.kind == Value::Kind::array && outer.text.find('O') != std::string::npos && outer.items.size() == 1) result = outer.items[0];
  const Value& dict = pickle.at(result);
  if (dict.kind != Value::Kind::dict)
    throw Error(ErrorCode::bad_input, "the pickled object is not a dict of arrays (as np.save({'motion': ...}) writes)",
                SourceLocation{source, 0, 0});
  PickledDict out;
  for (std::size_t k = 0; k + 1 < dict.items.size(); k += 2) {
    const Value& key = pickle.at(dict.items[k]);
    const Value& value = pickle.at(dict.items[k + 1]);
    if (key.kind != Value::Kind::text) continue;
    if (value.kind == Value::Kind::array && value.text.find('O') == std::string::npos && value.built) {
      out.arrays.emplace_back(key.text,
                              detail::decode(value.text, value.shape, value.bytes, source + ": '" + key.text + "'", budget_bytes));
    } else if (value.kind == Value::Kind::integer || value.kind == Value::Kind::real || value.kind == Value::Kind::boolean) {
      out.numbers.emplace_back(key.text, value.number);
    } else if (value.kind == Value::Kind::list || value.kind == Value::Kind::tuple) {
      std::vector<std::string> texts;
      for (std::size_t item : value.items)
        if (pickle.at(item).kind == Value::Kind::text) texts.push_back(pickle.at(item).text);
      if (texts.size() == value.items.size()) out.texts.emplace_back(key.text, std::move(texts));
    }
  }
  return out;
}

}  // namespace mtk::npy
