// Filled by the contact-law registry (contact/registry.hpp).
namespace qusi::contact {}
