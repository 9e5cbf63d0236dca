/* ----------------------------------------------------------------------
   lammps-cohesive: dense flows of cohesive grains in LAMMPS
   SPDX-License-Identifier: GPL-2.0-or-later

   check_var NAME number|integer [> A | >= A] [< B | <= B] [hint TEXT]
   check_var NAME choice WORD ... [hint TEXT]
   check_var NAME directory [FILE] [hint TEXT]

   The checks of the decks' variables, done in C++ rather than with `if`
   lines: an `if` on a value that is not a number ends in LAMMPS's own
   "If command boolean can only operate on numbers", and a folder given
   without its trailing slash in a path built as ${deckdir}lib/...  A value
   LAMMPS formulas or JSON would not take as written (.1, +1, 1., 016) is
   redefined in plain form (0.1, 1, 1, 16); a folder with exactly one
   trailing slash.  docs/check_var.md.
------------------------------------------------------------------------- */

#include "check_var.h"

#include "comm.h"
#include "error.h"
#include "input.h"
#include "platform.h"
#include "utils.h"
#include "variable.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

using namespace LAMMPS_NS;

static const char *const USAGE =
    "check_var NAME number|integer [> A | >= A] [< B | <= B] | choice WORD ... | "
    "directory [FILE], optionally followed by hint TEXT";

namespace {

bool is_digit(char c)
{
  return c >= '0' && c <= '9';
}

// a decimal number as C and LAMMPS read it: [+-] then digits with an
// optional decimal point (at least one digit), then an optional exponent
// [eE][+-]digits; nothing else (no blanks, hex, inf or nan)
bool is_decimal(const std::string &s)
{
  std::size_t i = 0, n = s.size(), digits = 0;
  if (i < n && (s[i] == '+' || s[i] == '-')) ++i;
  while (i < n && is_digit(s[i])) ++i, ++digits;
  if (i < n && s[i] == '.') {
    ++i;
    while (i < n && is_digit(s[i])) ++i, ++digits;
  }
  if (digits == 0) return false;
  if (i < n && (s[i] == 'e' || s[i] == 'E')) {
    ++i;
    if (i < n && (s[i] == '+' || s[i] == '-')) ++i;
    std::size_t exponent = 0;
    while (i < n && is_digit(s[i])) ++i, ++exponent;
    if (exponent == 0) return false;
  }
  return i == n;
}

// the plain form that LAMMPS formulas and JSON both take:
// -?(0|[1-9][0-9]*)(.[0-9]+)?([eE][+-]?[0-9]+)?
bool is_plain(const std::string &s)
{
  std::size_t i = 0, n = s.size();
  if (i < n && s[i] == '-') ++i;
  if (i >= n || !is_digit(s[i])) return false;
  if (s[i] == '0' && i + 1 < n && is_digit(s[i + 1])) return false;
  while (i < n && is_digit(s[i])) ++i;
  if (i < n && s[i] == '.') {
    ++i;
    if (i >= n || !is_digit(s[i])) return false;
    while (i < n && is_digit(s[i])) ++i;
  }
  if (i < n && (s[i] == 'e' || s[i] == 'E')) {
    ++i;
    if (i < n && (s[i] == '+' || s[i] == '-')) ++i;
    if (i >= n || !is_digit(s[i])) return false;
    while (i < n && is_digit(s[i])) ++i;
  }
  return i == n;
}

bool parse_number(const std::string &s, double &x)
{
  if (!is_decimal(s)) return false;
  x = std::strtod(s.c_str(), nullptr);
  return std::isfinite(x);
}

bool parse_integer(const std::string &s, long long &i)
{
  std::size_t k = (!s.empty() && (s[0] == '+' || s[0] == '-')) ? 1 : 0;
  if (k == s.size()) return false;
  for (; k < s.size(); ++k)
    if (!is_digit(s[k])) return false;
  errno = 0;
  i = std::strtoll(s.c_str(), nullptr, 10);
  return errno != ERANGE;
}

// the shortest %g form that reads back as x, in fixed notation up to 1e17
std::string plain_number(double x)
{
  char buf[40];
  int digits = 1;
  for (; digits < 17; ++digits) {
    std::snprintf(buf, sizeof(buf), "%.*g", digits, x);
    if (std::strtod(buf, nullptr) == x) break;
  }
  std::snprintf(buf, sizeof(buf), "%.*g", digits, x);
  if (x != 0.0) {
    const int exponent = (int) std::floor(std::log10(std::fabs(x)));
    if (exponent >= digits && exponent < 17)
      std::snprintf(buf, sizeof(buf), "%.*g", exponent + 1, x);
  }
  return buf;
}

struct Bound {
  bool given = false;
  bool strict = false;
  std::string op, text;    // as written: "> 0"
  double x = 0.0;
  long long i = 0;
};

}    // namespace

/* ---------------------------------------------------------------------- */

void CheckVar::command(int narg, char **arg)
{
  if (narg < 2) error->all(FLERR, "Illegal check_var command: usage: {}", USAGE);
  name = arg[0];
  if (narg >= 4 && std::string(arg[narg - 2]) == "hint") {
    hint = arg[narg - 1];
    narg -= 2;
  }

  const std::string kind = arg[1];
  if (kind == "number" || kind == "integer")
    check_number(narg, arg, kind == "integer");
  else if (kind == "choice")
    check_choice(narg, arg);
  else if (kind == "directory")
    check_directory(narg, arg);
  else
    error->all(FLERR, 1,
               "check_var {}: unknown kind '{}'; accepted: number, integer, choice, directory",
               name, kind);
}

/* ----------------------------------------------------------------------
   the current value of the variable (an error if it has none)
------------------------------------------------------------------------- */

void CheckVar::fetch()
{
  if (input->variable->find(name.c_str()) < 0)
    error->all(FLERR, "variable {} is not defined{}", name, hint.empty() ? "" : "; " + hint);
  const char *str = input->variable->retrieve(name.c_str());
  if (!str)
    error->all(FLERR,
               "variable {} is an atom- or vector-style variable; check_var takes a variable with "
               "one value",
               name);
  value = str;
}

/* ---------------------------------------------------------------------- */

void CheckVar::reject(const std::string &expected)
{
  std::string mesg =
      "variable " + name + " = " + (value.empty() ? "\"\"" : value) + ": " + expected;
  if (!hint.empty()) mesg += "; " + hint;
  error->all(FLERR, mesg);
}

/* ----------------------------------------------------------------------
   replace the value: delete the variable, define it as a string variable
------------------------------------------------------------------------- */

void CheckVar::redefine(const std::string &newvalue)
{
  std::string var = name, del = "delete", style = "string", val = newvalue;
  char *delete_args[2] = {&var[0], &del[0]};
  input->variable->set(2, delete_args);
  char *string_args[3] = {&var[0], &style[0], &val[0]};
  input->variable->set(3, string_args);
  if (comm->me == 0)
    utils::logmesg(lmp, "check_var: variable {} = {} redefined as {}\n", name, value, newvalue);
}

/* ---------------------------------------------------------------------- */

void CheckVar::check_number(int narg, char **arg, bool integer)
{
  const char *kind = integer ? "integer" : "number";
  Bound lower, upper;
  for (int iarg = 2; iarg < narg; iarg += 2) {
    const std::string op = arg[iarg];
    const bool is_lower = (op == ">" || op == ">=");
    if (!is_lower && op != "<" && op != "<=")
      error->all(FLERR, iarg,
                 "check_var {} {}: unknown argument '{}'; accepted: > A or >= A, < B or <= B, "
                 "then hint TEXT",
                 name, kind, op);
    if (iarg + 1 >= narg) error->all(FLERR, iarg, "check_var {}: '{}' needs a value", name, op);
    Bound &bound = is_lower ? lower : upper;
    if (bound.given)
      error->all(FLERR, iarg, "check_var {}: two {} bounds ('{} {}' and '{} {}')", name,
                 is_lower ? "lower" : "upper", bound.op, bound.text, op, arg[iarg + 1]);
    bound.given = true;
    bound.strict = (op.size() == 1);
    bound.op = op;
    bound.text = arg[iarg + 1];
    if (integer) {
      if (!parse_integer(bound.text, bound.i))
        error->all(FLERR, iarg + 1,
                   "check_var {} integer: the bound of '{}' must be an integer, got '{}'", name, op,
                   bound.text);
      bound.x = (double) bound.i;
    } else if (!parse_number(bound.text, bound.x))
      error->all(FLERR, iarg + 1,
                 "check_var {} number: the bound of '{}' must be a number, got '{}'", name, op,
                 bound.text);
  }

  std::string range;
  if (lower.given && upper.given)
    range = " in " + std::string(lower.strict ? "(" : "[") + lower.text + ", " + upper.text +
        (upper.strict ? ")" : "]");
  else if (lower.given)
    range = " " + lower.op + " " + lower.text;
  else if (upper.given)
    range = " " + upper.op + " " + upper.text;
  const std::string expected = std::string(integer ? "an integer" : "a number") + range;

  if (lower.given && upper.given) {
    bool empty;
    if (integer) {
      // the smallest and largest accepted integers, without overflow
      const long double lo = (long double) lower.i + (lower.strict ? 1 : 0);
      const long double hi = (long double) upper.i - (upper.strict ? 1 : 0);
      empty = lo > hi;
    } else
      empty = lower.x > upper.x || (lower.x == upper.x && (lower.strict || upper.strict));
    if (empty) error->all(FLERR, 2, "check_var {}: the range {} is empty", name, range.substr(4));
  }

  fetch();
  if (integer) {
    long long i;
    if (!parse_integer(value, i)) reject("expected " + expected);
    if (lower.given && (lower.strict ? i <= lower.i : i < lower.i)) reject("expected " + expected);
    if (upper.given && (upper.strict ? i >= upper.i : i > upper.i)) reject("expected " + expected);
    const std::string plain = std::to_string(i);
    if (plain != value) redefine(plain);
  } else {
    double x;
    if (!parse_number(value, x)) reject("expected " + expected);
    if (lower.given && (lower.strict ? x <= lower.x : x < lower.x)) reject("expected " + expected);
    if (upper.given && (upper.strict ? x >= upper.x : x > upper.x)) reject("expected " + expected);
    if (!is_plain(value)) redefine(plain_number(x));
  }
}

/* ---------------------------------------------------------------------- */

void CheckVar::check_choice(int narg, char **arg)
{
  if (narg < 3) error->all(FLERR, 1, "check_var {} choice: give the accepted words", name);
  fetch();
  std::string accepted;
  for (int iarg = 2; iarg < narg; ++iarg) {
    if (value == arg[iarg]) return;
    accepted += (iarg > 2 ? ", " : "") + std::string(arg[iarg]);
  }
  reject("accepted " + accepted);
}

/* ----------------------------------------------------------------------
   a folder, written with exactly one trailing slash so that ${NAME}FILE
   is a path; FILE (relative to the folder) must be readable
------------------------------------------------------------------------- */

void CheckVar::check_directory(int narg, char **arg)
{
  if (narg > 3)
    error->all(FLERR, 3, "check_var {} directory: takes one FILE, got {} words after 'directory'",
               name, narg - 2);
  const std::string file = (narg == 3) ? arg[2] : "";
  if (!file.empty() && file[0] == '/')
    error->all(FLERR, 2, "check_var {} directory: FILE '{}' must be relative to the folder", name,
               file);
  fetch();

  std::string folder = value;
  while (!folder.empty() && folder.back() == '/') folder.pop_back();
  if (folder.empty() && value.empty()) folder = ".";    // "" was the current folder
  folder += '/';

  const std::string path = folder + file;
  int found = 0;
  if (comm->me == 0)
    found = file.empty() ? platform::path_is_directory(folder) : platform::file_is_readable(path);
  MPI_Bcast(&found, 1, MPI_INT, 0, world);
  if (!found) reject(file.empty() ? "no folder " + folder : path + " not found");
  if (folder != value) redefine(folder);
}
