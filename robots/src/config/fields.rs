//! Each section's key names, read from the serde schema itself so messages never drift from it.

use super::schema::*;
use serde::de::{self, Deserialize, Deserializer, Visitor};

/// A deserializer that only records the field list a derived `Deserialize` asks for. Derived
/// impls pass their `FIELDS` constant to `deserialize_struct`; everything else fails at once.
struct FieldGrab<'a>(&'a mut &'static [&'static str]);

impl<'de> Deserializer<'de> for FieldGrab<'_> {
    type Error = de::value::Error;

    fn deserialize_any<V: Visitor<'de>>(self, _visitor: V) -> Result<V::Value, Self::Error> {
        Err(de::Error::custom("field names only"))
    }

    fn deserialize_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        fields: &'static [&'static str],
        _visitor: V,
    ) -> Result<V::Value, Self::Error> {
        *self.0 = fields;
        Err(de::Error::custom("field names only"))
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf option
        unit unit_struct newtype_struct seq tuple tuple_struct map enum identifier ignored_any
    }
}

/// The keys of a derived struct, in declaration order.
fn fields_of<T: for<'de> Deserialize<'de>>() -> &'static [&'static str] {
    let mut fields: &'static [&'static str] = &[];
    // The grab always "fails"; only the recorded list matters.
    let _ = T::deserialize(FieldGrab(&mut fields));
    fields
}

/// What a table at a path of the file is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Section {
    /// A schema struct with these keys.
    Struct(&'static [&'static str]),
    /// A table of free keys that the kind decides (`[joints]`, `[ros2.topics]`).
    FreeMap,
    /// Not a table of the schema (a table written where a value belongs is a type error).
    Other,
}

/// The section at `path` (`[]` is the top level).
pub(crate) fn section(path: &[&str]) -> Section {
    Section::Struct(match path {
        [] => fields_of::<Config>(),
        ["capabilities"] => fields_of::<Capabilities>(),
        ["end_effector"] => fields_of::<EndEffectorConfig>(),
        ["fence"] => fields_of::<FenceConfig>(),
        ["table"] => fields_of::<TableConfig>(),
        ["gripper"] => fields_of::<GripperConfig>(),
        ["range"] => fields_of::<RangeConfig>(),
        ["camera"] => fields_of::<CameraConfig>(),
        ["head"] => fields_of::<HeadConfig>(),
        ["base"] => fields_of::<BaseConfig>(),
        ["torso"] => fields_of::<TorsoConfig>(),
        ["flight"] => fields_of::<FlightConfig>(),
        ["aibo"] => fields_of::<AiboConfig>(),
        ["movement"] => fields_of::<MovementConfig>(),
        ["timeouts"] => fields_of::<TimeoutsConfig>(),
        ["sim"] => fields_of::<SimConfig>(),
        ["ros2"] => fields_of::<Ros2Config>(),
        ["joints"] | ["ros2", "topics"] => return Section::FreeMap,
        _ => return Section::Other,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_field_lists_come_from_the_schema() {
        let Section::Struct(top) = section(&[]) else { panic!("the top level is a struct") };
        assert_eq!(&top[..3], &["name", "kind", "backend"]);
        let Section::Struct(ee) = section(&["end_effector"]) else { panic!("end_effector is a struct") };
        assert!(ee.contains(&"max_speed") && ee.contains(&"home") && ee.contains(&"wait_timeout_s"));
        assert_eq!(section(&["ros2", "topics"]), Section::FreeMap);
        assert_eq!(section(&["end_effector", "home"]), Section::Other);
        // Every struct section of the top level is known here.
        for key in top {
            if ["name", "kind", "backend", "side", "part", "other_arm", "zero_g_at_start", "start"].contains(key) {
                continue;
            }
            assert_ne!(section(&[key]), Section::Other, "{key}");
        }
    }
}
