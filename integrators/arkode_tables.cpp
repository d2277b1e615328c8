// The ERK tables and ARK pairs of the installed SUNDIALS, with the orders it declares.
//
// How SUNDIALS 6.4.1 names its tables: ARKodeButcherTable_LoadERKByName compares the string with
// the spelling of each enumerator of ARKODE_ERKTableID (its name-to-ID lookup is generated from
// the same list as the enum), and 6.4.1 has no public ID-to-name function. So the rows below are
// the enumerators, stringified; the static_asserts tie their number and order to
// ARKODE_MIN_ERK_NUM..ARKODE_MAX_ERK_NUM, so a SUNDIALS with more tables fails to compile here
// instead of hiding a table, and at run time every row is loaded by ID and by name and the two
// tables compared coefficient by coefficient.
#include <array>
#include <cstdio>  // before arkode_butcher.h, which uses FILE
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>

#include <arkode/arkode_butcher.h>
#include <arkode/arkode_butcher_dirk.h>
#include <arkode/arkode_butcher_erk.h>

#include "integrators/arkode.hpp"

namespace qusi::integrators {

namespace {

#define QUSI_ARKODE_TABLE_ROW(id) \
  { id, #id }

template <class Id>
struct NamedId {
  Id id;
  const char* name;
};

constexpr std::array<NamedId<ARKODE_ERKTableID>, 15> kErkTables = {{
    QUSI_ARKODE_TABLE_ROW(ARKODE_HEUN_EULER_2_1_2),
    QUSI_ARKODE_TABLE_ROW(ARKODE_BOGACKI_SHAMPINE_4_2_3),
    QUSI_ARKODE_TABLE_ROW(ARKODE_ARK324L2SA_ERK_4_2_3),
    QUSI_ARKODE_TABLE_ROW(ARKODE_ZONNEVELD_5_3_4),
    QUSI_ARKODE_TABLE_ROW(ARKODE_ARK436L2SA_ERK_6_3_4),
    QUSI_ARKODE_TABLE_ROW(ARKODE_SAYFY_ABURUB_6_3_4),
    QUSI_ARKODE_TABLE_ROW(ARKODE_CASH_KARP_6_4_5),
    QUSI_ARKODE_TABLE_ROW(ARKODE_FEHLBERG_6_4_5),
    QUSI_ARKODE_TABLE_ROW(ARKODE_DORMAND_PRINCE_7_4_5),
    QUSI_ARKODE_TABLE_ROW(ARKODE_ARK548L2SA_ERK_8_4_5),
    QUSI_ARKODE_TABLE_ROW(ARKODE_VERNER_8_5_6),
    QUSI_ARKODE_TABLE_ROW(ARKODE_FEHLBERG_13_7_8),
    QUSI_ARKODE_TABLE_ROW(ARKODE_KNOTH_WOLKE_3_3),
    QUSI_ARKODE_TABLE_ROW(ARKODE_ARK437L2SA_ERK_7_3_4),
    QUSI_ARKODE_TABLE_ROW(ARKODE_ARK548L2SAb_ERK_8_4_5),
}};

struct ArkPair {
  const char* name;
  NamedId<ARKODE_ERKTableID> explicit_table;
  NamedId<ARKODE_DIRKTableID> implicit_table;
};

// The additive pairs of 6.4.1: each ERK table ARKODE_ARK*_ERK_* has its DIRK partner.
constexpr std::array<ArkPair, 5> kArkPairs = {{
    {"ARK324L2SA", QUSI_ARKODE_TABLE_ROW(ARKODE_ARK324L2SA_ERK_4_2_3),
     QUSI_ARKODE_TABLE_ROW(ARKODE_ARK324L2SA_DIRK_4_2_3)},
    {"ARK436L2SA", QUSI_ARKODE_TABLE_ROW(ARKODE_ARK436L2SA_ERK_6_3_4),
     QUSI_ARKODE_TABLE_ROW(ARKODE_ARK436L2SA_DIRK_6_3_4)},
    {"ARK437L2SA", QUSI_ARKODE_TABLE_ROW(ARKODE_ARK437L2SA_ERK_7_3_4),
     QUSI_ARKODE_TABLE_ROW(ARKODE_ARK437L2SA_DIRK_7_3_4)},
    {"ARK548L2SA", QUSI_ARKODE_TABLE_ROW(ARKODE_ARK548L2SA_ERK_8_4_5),
     QUSI_ARKODE_TABLE_ROW(ARKODE_ARK548L2SA_DIRK_8_4_5)},
    {"ARK548L2SAb", QUSI_ARKODE_TABLE_ROW(ARKODE_ARK548L2SAb_ERK_8_4_5),
     QUSI_ARKODE_TABLE_ROW(ARKODE_ARK548L2SAb_DIRK_8_4_5)},
}};

#undef QUSI_ARKODE_TABLE_ROW

static_assert(kErkTables.size() ==
                  static_cast<std::size_t>(ARKODE_MAX_ERK_NUM - ARKODE_MIN_ERK_NUM + 1),
              "the installed SUNDIALS has a different number of ERK tables: update kErkTables");
static_assert(
    [] {
      for (std::size_t i = 0; i < kErkTables.size(); ++i) {
        if (kErkTables[i].id != ARKODE_MIN_ERK_NUM + static_cast<int>(i)) return false;
      }
      return true;
    }(),
    "kErkTables must list the ERK table IDs in order, one row per ID");

struct TableDeleter {
  void operator()(ARKodeButcherTableMem* b) const noexcept { ARKodeButcherTable_Free(b); }
};
using TablePtr = std::unique_ptr<ARKodeButcherTableMem, TableDeleter>;

bool same_table(const ARKodeButcherTableMem& a, const ARKodeButcherTableMem& b) {
  if (a.stages != b.stages || a.q != b.q || a.p != b.p) return false;
  if ((a.d == nullptr) != (b.d == nullptr)) return false;
  const int s = a.stages;
  for (int i = 0; i < s; ++i) {
    if (a.b[i] != b.b[i] || a.c[i] != b.c[i]) return false;
    if (a.d != nullptr && a.d[i] != b.d[i]) return false;
    for (int j = 0; j < s; ++j) {
      if (a.A[i][j] != b.A[i][j]) return false;
    }
  }
  return true;
}

// Load a table by ID and by name; they must be the same table (the name row is ours, the ID row
// the library's).
template <class Id, class ById, class ByName>
TablePtr load_checked(const NamedId<Id>& row, ById by_id, ByName by_name) {
  TablePtr from_id(by_id(row.id));
  TablePtr from_name(by_name(row.name));
  if (!from_id || !from_name) {
    throw std::runtime_error(std::string("ARKODE could not load the Butcher table ") + row.name);
  }
  if (!same_table(*from_id, *from_name)) {
    throw std::logic_error(std::string("ARKODE table ") + row.name +
                           " loaded by name differs from the table with its ID: the name list "
                           "in integrators/arkode_tables.cpp is out of step with SUNDIALS");
  }
  return from_id;
}

TablePtr load_erk(const NamedId<ARKODE_ERKTableID>& row) {
  return load_checked(row, &ARKodeButcherTable_LoadERK, &ARKodeButcherTable_LoadERKByName);
}

TablePtr load_dirk(const NamedId<ARKODE_DIRKTableID>& row) {
  return load_checked(row, &ARKodeButcherTable_LoadDIRK, &ARKodeButcherTable_LoadDIRKByName);
}

std::vector<ErkTableInfo> build_erk_list() {
  std::vector<ErkTableInfo> out;
  for (const auto& row : kErkTables) {
    const TablePtr b = load_erk(row);
    out.push_back({row.name, b->stages, b->q, b->d != nullptr ? b->p : 0});
  }
  return out;
}

std::vector<ImexTableInfo> build_imex_list() {
  std::vector<ImexTableInfo> out;
  for (const ArkPair& pair : kArkPairs) {
    const TablePtr e = load_erk(pair.explicit_table);
    const TablePtr i = load_dirk(pair.implicit_table);
    if (e->stages != i->stages || e->q != i->q || e->p != i->p) {
      throw std::logic_error(std::string("ARK pair ") + pair.name +
                             ": the ERK and DIRK halves declare different stages or orders");
    }
    out.push_back(
        {pair.name, pair.explicit_table.name, pair.implicit_table.name, e->stages, e->q, e->p});
  }
  return out;
}

}  // namespace

const std::vector<ErkTableInfo>& arkode_erk_tables() {
  static const std::vector<ErkTableInfo> list = build_erk_list();
  return list;
}

const std::vector<ImexTableInfo>& arkode_imex_tables() {
  static const std::vector<ImexTableInfo> list = build_imex_list();
  return list;
}

}  // namespace qusi::integrators
