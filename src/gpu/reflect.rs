//! What a SPIR-V module binds, read by naga rather than written by hand, so pipeline layouts
//! cannot drift from the shaders: descriptor bindings, the push-constant block's size, the
//! compute workgroup size and the vertex inputs.

use std::collections::BTreeMap;

use ash::vk;
use naga::{AddressSpace, Binding, ImageClass, ScalarKind, ShaderStage, TypeInner};

#[derive(Debug, Clone, PartialEq)]
pub struct Reflection {
    pub stage: vk::ShaderStageFlags,
    pub entry_point: String,
    /// (set, binding) -> (type, array count).
    pub bindings: BTreeMap<(u32, u32), (vk::DescriptorType, u32)>,
    pub push_constant_size: u32,
    pub workgroup_size: [u32; 3],
    /// Vertex shader inputs: (location, format, size in bytes).
    pub vertex_inputs: Vec<(u32, vk::Format, u32)>,
    /// Number of fragment colour outputs.
    pub colour_outputs: u32,
}

fn vertex_format(inner: &TypeInner) -> Option<(vk::Format, u32)> {
    match inner {
        TypeInner::Scalar(s) if s.kind == ScalarKind::Float && s.width == 4 => Some((vk::Format::R32_SFLOAT, 4)),
        TypeInner::Scalar(s) if s.kind == ScalarKind::Uint && s.width == 4 => Some((vk::Format::R32_UINT, 4)),
        TypeInner::Vector { size, scalar } if scalar.kind == ScalarKind::Float && scalar.width == 4 => {
            let n = *size as u32;
            let f = match n {
                2 => vk::Format::R32G32_SFLOAT,
                3 => vk::Format::R32G32B32_SFLOAT,
                _ => vk::Format::R32G32B32A32_SFLOAT,
            };
            Some((f, 4 * n))
        }
        _ => None,
    }
}

/// SPIR-V that reflection cannot read or that uses what daylit's binding model does not have.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReflectError {
    #[error("SPIR-V reflection: {0}")]
    Parse(String),
    #[error("{0}")]
    Unsupported(String),
}

pub fn reflect(spirv: &[u32]) -> Result<Reflection, ReflectError> {
    let bytes: &[u8] = bytemuck::cast_slice(spirv);
    let options = naga::front::spv::Options { adjust_coordinate_space: false, ..Default::default() };
    let module = naga::front::spv::parse_u8_slice(bytes, &options).map_err(|e| ReflectError::Parse(e.to_string()))?;
    let ep = module.entry_points.first().ok_or(ReflectError::Unsupported("SPIR-V module has no entry point".into()))?;
    let stage = match ep.stage {
        ShaderStage::Vertex => vk::ShaderStageFlags::VERTEX,
        ShaderStage::Fragment => vk::ShaderStageFlags::FRAGMENT,
        ShaderStage::Compute => vk::ShaderStageFlags::COMPUTE,
        other => return Err(ReflectError::Unsupported(format!("unsupported shader stage {other:?}"))),
    };
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).map_err(|e| ReflectError::Parse(format!("layout: {e}")))?;
    let mut bindings = BTreeMap::new();
    let mut push_constant_size = 0;
    for (_, var) in module.global_variables.iter() {
        let inner = &module.types[var.ty].inner;
        let (inner, count) = match inner {
            TypeInner::BindingArray { base, size } => {
                let n = match size {
                    naga::ArraySize::Constant(n) => n.get(),
                    _ => {
                        return Err(ReflectError::Unsupported(
                            "runtime-sized descriptor arrays are not supported (no bindless)".into(),
                        ))
                    }
                };
                (&module.types[*base].inner, n)
            }
            other => (other, 1),
        };
        let ty = match var.space {
            AddressSpace::Uniform => vk::DescriptorType::UNIFORM_BUFFER,
            AddressSpace::Storage { .. } => vk::DescriptorType::STORAGE_BUFFER,
            AddressSpace::Handle => match inner {
                TypeInner::Image { class: ImageClass::Storage { .. }, .. } => vk::DescriptorType::STORAGE_IMAGE,
                TypeInner::Image { .. } => vk::DescriptorType::SAMPLED_IMAGE,
                TypeInner::Sampler { .. } => vk::DescriptorType::SAMPLER,
                other => return Err(ReflectError::Unsupported(format!("unsupported handle type {other:?}"))),
            },
            AddressSpace::Immediate => {
                push_constant_size = push_constant_size.max(layouter[var.ty].size);
                continue;
            }
            _ => continue,
        };
        let b =
            var.binding.as_ref().ok_or(ReflectError::Unsupported("resource without a binding decoration".into()))?;
        bindings.insert((b.group, b.binding), (ty, count));
    }
    let mut vertex_inputs = Vec::new();
    let mut colour_outputs = 0;
    if ep.stage == ShaderStage::Vertex {
        for arg in &ep.function.arguments {
            if let Some(Binding::Location { location, .. }) = arg.binding {
                let (format, size) = vertex_format(&module.types[arg.ty].inner).ok_or_else(|| {
                    ReflectError::Unsupported(format!(
                        "vertex input at location {location} is not a float scalar or vector or a uint"
                    ))
                })?;
                vertex_inputs.push((location, format, size));
            }
        }
        vertex_inputs.sort_by_key(|v| v.0);
    }
    if ep.stage == ShaderStage::Fragment {
        if let Some(result) = &ep.function.result {
            colour_outputs = match (&result.binding, &module.types[result.ty].inner) {
                (Some(Binding::Location { .. }), _) => 1,
                (_, TypeInner::Struct { members, .. }) => {
                    members.iter().filter(|m| matches!(m.binding, Some(Binding::Location { .. }))).count() as u32
                }
                _ => 0,
            };
        }
    }
    Ok(Reflection {
        stage,
        entry_point: ep.name.clone(),
        bindings,
        push_constant_size,
        workgroup_size: ep.workgroup_size,
        vertex_inputs,
        colour_outputs,
    })
}

#[cfg(test)]
mod tests {
    use crate::gpu::reflect::*;
    use crate::gpu::shaders;

    #[test]
    fn compute_shader_reflects_bindings_push_constants_and_local_size() {
        let r = reflect(shaders::LIGHTING_SUN_SHADING_COMP.spirv).unwrap();
        assert_eq!(r.stage, vk::ShaderStageFlags::COMPUTE);
        assert_eq!(r.workgroup_size, [8, 8, 1]);
        assert_eq!(r.push_constant_size, 48);
        let types: Vec<_> = r.bindings.iter().map(|(k, v)| (*k, v.0)).collect();
        assert_eq!(
            types,
            vec![
                ((0, 0), vk::DescriptorType::STORAGE_IMAGE),
                ((0, 1), vk::DescriptorType::STORAGE_IMAGE),
                ((0, 2), vk::DescriptorType::STORAGE_IMAGE),
                ((0, 3), vk::DescriptorType::STORAGE_IMAGE)
            ]
        );
    }

    #[test]
    fn vertex_shader_reflects_interleaved_inputs_and_fragment_its_outputs() {
        let v = reflect(shaders::GBUFFER_VERT.spirv).unwrap();
        let locations: Vec<u32> = v.vertex_inputs.iter().map(|x| x.0).collect();
        assert_eq!(locations, vec![0, 1, 2, 3, 4, 5]);
        let formats: Vec<vk::Format> = v.vertex_inputs.iter().map(|x| x.1).collect();
        use vk::Format as F;
        let expected = [
            F::R32G32B32_SFLOAT,
            F::R32G32B32_SFLOAT,
            F::R32G32B32_SFLOAT,
            F::R32_SFLOAT,
            F::R32G32_SFLOAT,
            F::R32_UINT,
        ];
        assert_eq!(formats, expected);
        // The inputs take exactly the scene's vertex, in its field order.
        assert_eq!(
            v.vertex_inputs.iter().map(|x| x.2).sum::<u32>() as usize,
            std::mem::size_of::<crate::scene::Vertex>()
        );
        assert_eq!(v.push_constant_size, 112);
        let f = reflect(shaders::GBUFFER_FRAG.spirv).unwrap();
        assert_eq!(f.colour_outputs, 4);
        let faces: Vec<_> = f.bindings.iter().map(|(k, v)| (*k, v.0)).collect();
        assert_eq!(faces, vec![((0, 0), vk::DescriptorType::STORAGE_BUFFER)]);
    }
}
