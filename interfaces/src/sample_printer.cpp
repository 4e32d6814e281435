#include "foothold/runtime/sample_printer.hpp"

#include <cstdio>
#include <memory>
#include <sstream>
#include <stdexcept>

#include <fastdds/dds/topic/TopicDataType.hpp>
#include <fastrtps/rtps/common/SerializedPayload.h>
#include <fastrtps/types/DynamicData.h>
#include <fastrtps/types/DynamicDataFactory.h>
#include <fastrtps/types/DynamicPubSubType.h>
#include <fastrtps/types/MemberDescriptor.h>
#include <fastrtps/types/TypeObjectFactory.h>

#include "foothold/runtime/channel.hpp"

namespace types = eprosima::fastrtps::types;

namespace foothold::runtime {
namespace {

std::string number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.9g", value);
  return text;
}

/// The value of element/member `id` of `data` as text when it is a primitive, else "".
bool primitive_text(types::DynamicData& data, types::MemberId id, std::string& out) {
  {
    double v;
    if (data.get_float64_value(v, id) == types::ReturnCode_t::RETCODE_OK) return out = number(v), true;
  }
  {
    std::uint64_t v;
    if (data.get_uint64_value(v, id) == types::ReturnCode_t::RETCODE_OK) return out = std::to_string(v), true;
  }
  {
    std::int64_t v;
    if (data.get_int64_value(v, id) == types::ReturnCode_t::RETCODE_OK) return out = std::to_string(v), true;
  }
  {
    std::uint32_t v;
    if (data.get_uint32_value(v, id) == types::ReturnCode_t::RETCODE_OK) return out = std::to_string(v), true;
  }
  {
    std::int32_t v;
    if (data.get_int32_value(v, id) == types::ReturnCode_t::RETCODE_OK) return out = std::to_string(v), true;
  }
  {
    bool v;
    if (data.get_bool_value(v, id) == types::ReturnCode_t::RETCODE_OK) return out = v ? "true" : "false", true;
  }
  {
    std::string v;
    if (data.get_enum_value(v, id) == types::ReturnCode_t::RETCODE_OK) return out = v, true;
  }
  {
    std::string v;
    if (data.get_string_value(v, id) == types::ReturnCode_t::RETCODE_OK) return out = "\"" + v + "\"", true;
  }
  {
    float v;
    if (data.get_float32_value(v, id) == types::ReturnCode_t::RETCODE_OK) return out = number(v), true;
  }
  return false;
}

void print_value(types::DynamicData& data, std::ostringstream& out, const std::string& indent);

void print_collection(types::DynamicData& data, std::ostringstream& out, const std::string& indent) {
  const std::uint32_t count = data.get_item_count();
  std::string first;
  if (count == 0) {
    out << " []\n";
    return;
  }
  if (primitive_text(data, 0, first)) {
    out << " [" << first;
    for (std::uint32_t i = 1; i < count; ++i) {
      std::string text;
      primitive_text(data, i, text);
      out << ", " << text;
    }
    out << "]\n";
    return;
  }
  out << "\n";
  for (std::uint32_t i = 0; i < count; ++i) {
    types::DynamicData* element = data.loan_value(i);
    if (!element) continue;
    out << indent << "- ";
    std::ostringstream nested;
    print_value(*element, nested, indent + "  ");
    std::string text = nested.str();
    // The first member goes on the dash line.
    out << (text.rfind(indent + "  ", 0) == 0 ? text.substr(indent.size() + 2) : text);
    data.return_loaned_value(element);
  }
}

void print_value(types::DynamicData& data, std::ostringstream& out, const std::string& indent) {
  const auto kind = data.get_kind();
  if (kind == types::TK_ARRAY || kind == types::TK_SEQUENCE) {
    print_collection(data, out, indent);
    return;
  }
  for (std::uint32_t i = 0; i < data.get_item_count(); ++i) {
    const types::MemberId id = data.get_member_id_at_index(i);
    types::MemberDescriptor descriptor;
    data.get_descriptor(descriptor, id);
    out << indent << descriptor.get_name() << ":";
    std::string text;
    const auto member_kind = descriptor.get_kind();
    if (member_kind != types::TK_STRUCTURE && member_kind != types::TK_ARRAY &&
        member_kind != types::TK_SEQUENCE && primitive_text(data, id, text)) {
      out << " " << text << "\n";
      continue;
    }
    types::DynamicData* member = data.loan_value(id);
    if (!member) {
      out << " ?\n";
      continue;
    }
    const auto loaned_kind = member->get_kind();   // typedefs (Vector3) resolve here
    if (loaned_kind == types::TK_ARRAY || loaned_kind == types::TK_SEQUENCE) {
      print_collection(*member, out, indent + "  ");
    } else {
      out << "\n";
      print_value(*member, out, indent + "  ");
    }
    data.return_loaned_value(member);
  }
}

}  // namespace

struct SamplePrinter::Impl {
  std::unique_ptr<eprosima::fastdds::dds::TopicDataType> support;
  types::DynamicType_ptr dynamic_type;
  std::unique_ptr<types::DynamicPubSubType> dynamic_support;
  types::DynamicData* data = nullptr;
};

SamplePrinter::SamplePrinter(const std::string& type_name) : impl_(new Impl) {
  const MessageType* type = find_message_type(type_name);
  if (!type) {
    delete impl_;
    throw std::runtime_error(type_name + " is not a foothold type");
  }
  register_type_objects();
  impl_->support.reset(type->make_type_support());
  auto* factory = types::TypeObjectFactory::get_instance();
  const auto* identifier = factory->get_type_identifier(type_name, true);
  const auto* object = factory->get_type_object(type_name, true);
  if (!identifier || !object) {
    delete impl_;
    throw std::runtime_error("no TypeObject registered for " + type_name);
  }
  impl_->dynamic_type = factory->build_dynamic_type(type_name, identifier, object);
  impl_->dynamic_support = std::make_unique<types::DynamicPubSubType>(impl_->dynamic_type);
  impl_->data = types::DynamicDataFactory::get_instance()->create_data(impl_->dynamic_type);
}

SamplePrinter::~SamplePrinter() {
  if (impl_->data) types::DynamicDataFactory::get_instance()->delete_data(impl_->data);
  delete impl_;
}

std::string SamplePrinter::print(void* sample) {
  // Static type -> CDR -> dynamic data: the wire format is what both agree on.
  eprosima::fastrtps::rtps::SerializedPayload_t payload(
      impl_->support->getSerializedSizeProvider(sample)());
  if (!impl_->support->serialize(sample, &payload) ||
      !impl_->dynamic_support->deserialize(&payload, impl_->data))
    throw std::runtime_error("cannot convert the sample to dynamic data");
  std::ostringstream out;
  print_value(*impl_->data, out, "");
  return out.str();
}

}  // namespace foothold::runtime
