//! Deserialisation of the wire types where serde's derives would lose the failing field:
//! the values that are one of several shapes (an analysis switch, a layout, a z plane),
//! and the names of a closed set that validation reports with every other violation.

use super::wire::{LayoutDto, LayoutPreset, LinkPlanesDto, PlacementDto, PlanesDto, Toggle};
use serde::de::value::{MapAccessDeserializer, SeqAccessDeserializer, StrDeserializer};
use serde::de::{DeserializeOwned, Error, MapAccess, SeqAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;
use std::marker::PhantomData;

/// A name of a closed set as given: known, or unknown and kept so that validation
/// reports it together with every other violation (serde would stop at the first). Its
/// schema is the set's (`#[schema(value_type = …)]` on the field): an unknown name is
/// not a valid document.
#[derive(Debug, Clone, PartialEq)]
pub enum Choice<T> {
    Known(T),
    Unknown(String),
}

impl<T: Default> Default for Choice<T> {
    fn default() -> Self {
        Choice::Known(T::default())
    }
}

impl<'de, T: DeserializeOwned> Deserialize<'de> for Choice<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let name = String::deserialize(d)?;
        let parsed = T::deserialize(StrDeserializer::<serde::de::value::Error>::new(&name));
        Ok(parsed.map_or(Choice::Unknown(name), Choice::Known))
    }
}

impl<T: Serialize> Serialize for Choice<T> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Choice::Known(t) => t.serialize(s),
            Choice::Unknown(name) => s.serialize_str(name),
        }
    }
}

/// A value that is a boolean or an object, the object read by `T` so that its errors
/// keep their path.
struct SwitchOrObject<T>(PhantomData<T>);

impl<'de, T: Deserialize<'de>> Visitor<'de> for SwitchOrObject<T> {
    type Value = Toggle<T>;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("true, false or an object of settings")
    }

    fn visit_bool<E: Error>(self, v: bool) -> Result<Self::Value, E> {
        Ok(Toggle::Switch(v))
    }

    fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Self::Value, A::Error> {
        T::deserialize(MapAccessDeserializer::new(map)).map(Toggle::With)
    }
}

impl<'de, T: Deserialize<'de>> Deserialize<'de> for Toggle<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(SwitchOrObject(PhantomData))
    }
}

struct Layout;

impl<'de> Visitor<'de> for Layout {
    type Value = LayoutDto;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a layout name (twin_180, mirrored) or a list of two placements")
    }

    fn visit_str<E: Error>(self, v: &str) -> Result<Self::Value, E> {
        LayoutPreset::deserialize(StrDeserializer::new(v)).map(LayoutDto::Preset)
    }

    fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<Self::Value, A::Error> {
        Vec::<PlacementDto>::deserialize(SeqAccessDeserializer::new(seq)).map(LayoutDto::Placements)
    }
}

impl<'de> Deserialize<'de> for LayoutDto {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(Layout)
    }
}

struct Planes;

impl<'de> Visitor<'de> for Planes {
    type Value = PlanesDto;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a z plane (mm) or an object {crank, coupler, rocker} of planes")
    }

    fn visit_f64<E: Error>(self, v: f64) -> Result<Self::Value, E> {
        Ok(PlanesDto::Uniform(v))
    }

    fn visit_i64<E: Error>(self, v: i64) -> Result<Self::Value, E> {
        Ok(PlanesDto::Uniform(v as f64))
    }

    fn visit_u64<E: Error>(self, v: u64) -> Result<Self::Value, E> {
        Ok(PlanesDto::Uniform(v as f64))
    }

    fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Self::Value, A::Error> {
        LinkPlanesDto::deserialize(MapAccessDeserializer::new(map)).map(PlanesDto::PerLink)
    }
}

impl<'de> Deserialize<'de> for PlanesDto {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(Planes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::Link;
    use crate::input::wire::FrfDto;
    use serde_json::json;

    #[test]
    fn an_unknown_name_is_kept_for_validation_and_a_known_one_parsed() {
        let known: Choice<Link> = serde_json::from_value(json!("rocker")).unwrap();
        let unknown: Choice<Link> = serde_json::from_value(json!("piston")).unwrap();
        assert_eq!(known, Choice::Known(Link::Rocker));
        assert_eq!(unknown, Choice::Unknown("piston".into()));
        assert_eq!(serde_json::to_value(&unknown).unwrap(), json!("piston"));
        assert!(serde_json::from_value::<Choice<Link>>(json!(3)).is_err());
    }

    #[test]
    fn a_bad_setting_inside_a_switch_keeps_its_path() {
        let e = serde_path_to_error::deserialize::<_, Toggle<FrfDto>>(json!({"points": "many"}))
            .unwrap_err();
        assert_eq!(e.path().to_string(), "points");
        let on: Toggle<FrfDto> = serde_json::from_value(json!(true)).unwrap();
        assert_eq!(on, Toggle::Switch(true));
        assert!(serde_json::from_value::<Toggle<FrfDto>>(json!(3)).is_err());
    }

    #[test]
    fn layouts_and_planes_read_each_shape() {
        let l: LayoutDto = serde_json::from_value(json!("mirrored")).unwrap();
        assert_eq!(l, LayoutDto::Preset(LayoutPreset::Mirrored));
        let p: PlanesDto = serde_json::from_value(json!(12)).unwrap();
        assert_eq!(p, PlanesDto::Uniform(12.0));
        let e =
            serde_path_to_error::deserialize::<_, LayoutDto>(json!([{"mirror": 3}])).unwrap_err();
        assert_eq!(e.path().to_string(), "[0].mirror");
    }
}
