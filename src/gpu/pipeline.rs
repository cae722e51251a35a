//! Compute and graphics pipelines whose layouts come from reflection. Resources are bound with
//! push descriptors (set 0), checked against what the shader declares: a missing or mistyped
//! binding, or a push-constant block of the wrong size, is an error, not a silent mismatch.

use std::collections::BTreeMap;
use std::sync::Arc;

use ash::vk;
use bytemuck::Pod;

use crate::gpu::commands;
use crate::gpu::device::Device;
use crate::gpu::limits;
use crate::gpu::reflect::{reflect, Reflection};
use crate::gpu::GpuError;

/// A resource for one binding of a pipeline.
#[derive(Debug, Clone, Copy)]
pub enum Bound {
    StorageImage(vk::ImageView),
    StorageBuffer(vk::Buffer),
    /// A buffer read through a uniform block: on a CPU driver the loads of a block every
    /// invocation reads alike are scalar, where a storage buffer's are gathered per lane.
    UniformBuffer(vk::Buffer),
    /// An image read through a sampler (`texture2D` in GLSL), in SHADER_READ_ONLY_OPTIMAL.
    SampledImage(vk::ImageView),
    Sampler(vk::Sampler),
}

struct Layout {
    set_layout: vk::DescriptorSetLayout,
    raw: vk::PipelineLayout,
    bindings: BTreeMap<u32, (vk::DescriptorType, u32)>,
    push_constants: Option<(vk::ShaderStageFlags, u32)>,
    device: Arc<Device>,
}

impl Drop for Layout {
    fn drop(&mut self) {
        // SAFETY: the pipeline using the layout is destroyed first (`Pipeline::drop` runs
        // before its fields drop); a null handle (creation failed) is a no-op to destroy.
        unsafe {
            self.device.raw.destroy_pipeline_layout(self.raw, None);
            self.device.raw.destroy_descriptor_set_layout(self.set_layout, None);
        }
    }
}

fn create_layout(device: &Arc<Device>, name: &str, stages: &[Reflection]) -> Result<Layout, GpuError> {
    let mut merged: BTreeMap<u32, (vk::DescriptorType, u32, vk::ShaderStageFlags)> = BTreeMap::new();
    let mut push: Option<(vk::ShaderStageFlags, u32)> = None;
    for r in stages {
        for (&(set, binding), &(ty, count)) in &r.bindings {
            if set != 0 {
                return Err(GpuError::Shader(format!(
                    "{name}: binding set {set}; daylit binds everything in set 0 with push descriptors"
                )));
            }
            let e = merged.entry(binding).or_insert((ty, count, vk::ShaderStageFlags::empty()));
            if e.0 != ty {
                return Err(GpuError::Shader(format!(
                    "{name}: binding {binding} is {:?} in one stage, {ty:?} in another",
                    e.0
                )));
            }
            e.2 |= r.stage;
        }
        if r.push_constant_size > 0 {
            let p = push.get_or_insert((vk::ShaderStageFlags::empty(), 0));
            p.0 |= r.stage;
            p.1 = p.1.max(r.push_constant_size);
        }
    }
    if let Some((_, size)) = push {
        if size > device.info.max_push_constants {
            return Err(GpuError::Shader(format!(
                "{name}: {size} bytes of push constants, device allows {}",
                device.info.max_push_constants
            )));
        }
    }
    let vk_bindings: Vec<vk::DescriptorSetLayoutBinding> = merged
        .iter()
        .map(|(&b, &(ty, count, stages))| {
            vk::DescriptorSetLayoutBinding::default()
                .binding(b)
                .descriptor_type(ty)
                .descriptor_count(count)
                .stage_flags(stages)
        })
        .collect();
    let info = vk::DescriptorSetLayoutCreateInfo::default()
        .flags(vk::DescriptorSetLayoutCreateFlags::PUSH_DESCRIPTOR_KHR)
        .bindings(&vk_bindings);
    // SAFETY: valid create infos; the `Layout` destroys both (also when the second fails).
    let set_layout = unsafe { device.raw.create_descriptor_set_layout(&info, None) }?;
    let mut layout = Layout {
        set_layout,
        raw: vk::PipelineLayout::null(),
        bindings: merged.into_iter().map(|(b, (t, c, _))| (b, (t, c))).collect(),
        push_constants: push,
        device: device.clone(),
    };
    let ranges: Vec<vk::PushConstantRange> =
        push.iter().map(|&(stages, size)| vk::PushConstantRange::default().stage_flags(stages).size(size)).collect();
    let set_layouts = [set_layout];
    layout.raw = unsafe {
        device.raw.create_pipeline_layout(
            &vk::PipelineLayoutCreateInfo::default().set_layouts(&set_layouts).push_constant_ranges(&ranges),
            None,
        )
    }?;
    Ok(layout)
}

fn shader_module(device: &Device, spirv: &[u32]) -> Result<vk::ShaderModule, GpuError> {
    // SAFETY: the words are SPIR-V produced by glslang at build time.
    Ok(unsafe { device.raw.create_shader_module(&vk::ShaderModuleCreateInfo::default().code(spirv), None) }?)
}

/// A pipeline of either kind, with the layout derived from its shaders.
pub struct Pipeline {
    pub name: String,
    pub raw: vk::Pipeline,
    pub bind_point: vk::PipelineBindPoint,
    /// Compute only: the shader's local size.
    pub workgroup_size: [u32; 3],
    layout: Layout,
    device: Arc<Device>,
}

/// Fixed-function state of a graphics pipeline that reflection cannot know.
/// How a graphics pipeline's colour attachments take its fragments' colours.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Blend {
    /// The fragment replaces what is there.
    Replace,
    /// The fragment adds to what is there (ONE + ONE).
    Add,
    /// The fragment is drawn over what is there by its alpha (text over an image); the
    /// attachment's alpha is kept.
    Over,
}

pub struct GraphicsDesc<'a> {
    pub colour_formats: &'a [vk::Format],
    /// The depth (or depth-stencil) attachment's format; a format with stencil is also the
    /// stencil attachment's.
    pub depth_format: Option<vk::Format>,
    pub depth_compare: vk::CompareOp,
    pub depth_write: bool,
    /// Two-sided stencil state (front faces, back faces); `None` leaves the stencil test off.
    pub stencil: Option<(vk::StencilOpState, vk::StencilOpState)>,
    pub cull_mode: vk::CullModeFlags,
    /// Bytes per vertex in the single interleaved vertex buffer.
    pub vertex_stride: u32,
    /// How the colour attachments take what the fragments write.
    pub blend: Blend,
    /// The stencil reference is set per draw (`vkCmdSetStencilReference`).
    pub dynamic_stencil_reference: bool,
}

impl<'a> GraphicsDesc<'a> {
    /// A pipeline that only writes colour (no depth, stencil or vertex buffer, both faces
    /// drawn): full-screen passes and screen-space quads.
    pub fn colour_only(colour_formats: &'a [vk::Format], blend: Blend) -> GraphicsDesc<'a> {
        GraphicsDesc {
            colour_formats,
            depth_format: None,
            depth_compare: vk::CompareOp::ALWAYS,
            depth_write: false,
            stencil: None,
            cull_mode: vk::CullModeFlags::NONE,
            vertex_stride: 0,
            blend,
            dynamic_stencil_reference: false,
        }
    }

    fn has_stencil(&self) -> bool {
        matches!(self.depth_format, Some(vk::Format::D32_SFLOAT_S8_UINT | vk::Format::D24_UNORM_S8_UINT))
    }
}

impl Pipeline {
    pub fn compute(device: &Arc<Device>, name: &str, spirv: &[u32]) -> Result<Self, GpuError> {
        let r = reflect(spirv).map_err(|e| GpuError::Shader(format!("{name}: {e}")))?;
        let layout = create_layout(device, name, std::slice::from_ref(&r))?;
        let module = shader_module(device, spirv)?;
        let entry = std::ffi::CString::new(r.entry_point.clone()).unwrap();
        let stage = vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::COMPUTE)
            .module(module)
            .name(&entry);
        let info = vk::ComputePipelineCreateInfo::default().stage(stage).layout(layout.raw);
        // SAFETY: module and layout are valid; the module is destroyed after creation.
        let result = unsafe { device.raw.create_compute_pipelines(vk::PipelineCache::null(), &[info], None) };
        unsafe { device.raw.destroy_shader_module(module, None) };
        let raw = result.map_err(|(_, e)| GpuError::Vulkan(e))?[0];
        commands::set_name(device, raw, name);
        Ok(Self {
            name: name.into(),
            raw,
            bind_point: vk::PipelineBindPoint::COMPUTE,
            workgroup_size: r.workgroup_size,
            layout,
            device: device.clone(),
        })
    }

    pub fn graphics(
        device: &Arc<Device>,
        name: &str,
        vertex: &[u32],
        fragment: Option<&[u32]>,
        desc: &GraphicsDesc,
    ) -> Result<Self, GpuError> {
        let rv = reflect(vertex).map_err(|e| GpuError::Shader(format!("{name} (vertex): {e}")))?;
        let rf = match fragment {
            Some(f) => Some(reflect(f).map_err(|e| GpuError::Shader(format!("{name} (fragment): {e}")))?),
            None => None,
        };
        let colour_outputs = rf.as_ref().map_or(0, |r| r.colour_outputs);
        if colour_outputs as usize != desc.colour_formats.len() {
            return Err(GpuError::Shader(format!(
                "{name}: fragment shader writes {} colour outputs, pipeline has {} attachments",
                colour_outputs,
                desc.colour_formats.len()
            )));
        }
        let mut offset = 0;
        let mut attributes = Vec::new();
        for &(location, format, size) in &rv.vertex_inputs {
            attributes.push(
                vk::VertexInputAttributeDescription::default()
                    .location(location)
                    .binding(0)
                    .format(format)
                    .offset(offset),
            );
            offset += size;
        }
        if !rv.vertex_inputs.is_empty() && offset != desc.vertex_stride {
            return Err(GpuError::Shader(format!(
                "{name}: vertex inputs take {offset} bytes, the vertex is {} bytes",
                desc.vertex_stride
            )));
        }
        let mut reflections = vec![rv.clone()];
        reflections.extend(rf.clone());
        let layout = create_layout(device, name, &reflections)?;
        let vm = shader_module(device, vertex)?;
        let fm = match fragment.map(|f| shader_module(device, f)).transpose() {
            Ok(m) => m,
            Err(e) => {
                // SAFETY: the vertex module was created above and is not used by anything.
                unsafe { device.raw.destroy_shader_module(vm, None) };
                return Err(e);
            }
        };
        let ve = std::ffi::CString::new(rv.entry_point).unwrap_or_default();
        let fe = std::ffi::CString::new(rf.map(|r| r.entry_point).unwrap_or_default()).unwrap_or_default();
        let mut stages =
            vec![vk::PipelineShaderStageCreateInfo::default().stage(vk::ShaderStageFlags::VERTEX).module(vm).name(&ve)];
        if let Some(fm) = fm {
            stages.push(
                vk::PipelineShaderStageCreateInfo::default().stage(vk::ShaderStageFlags::FRAGMENT).module(fm).name(&fe),
            );
        }
        let vertex_bindings = [vk::VertexInputBindingDescription::default().binding(0).stride(desc.vertex_stride)];
        let vertex_input = if attributes.is_empty() {
            vk::PipelineVertexInputStateCreateInfo::default()
        } else {
            vk::PipelineVertexInputStateCreateInfo::default()
                .vertex_binding_descriptions(&vertex_bindings)
                .vertex_attribute_descriptions(&attributes)
        };
        let assembly =
            vk::PipelineInputAssemblyStateCreateInfo::default().topology(vk::PrimitiveTopology::TRIANGLE_LIST);
        let viewport = vk::PipelineViewportStateCreateInfo::default().viewport_count(1).scissor_count(1);
        let raster = vk::PipelineRasterizationStateCreateInfo::default()
            .polygon_mode(vk::PolygonMode::FILL)
            .cull_mode(desc.cull_mode)
            .front_face(vk::FrontFace::COUNTER_CLOCKWISE)
            .line_width(1.0);
        let multisample =
            vk::PipelineMultisampleStateCreateInfo::default().rasterization_samples(vk::SampleCountFlags::TYPE_1);
        let mut depth = vk::PipelineDepthStencilStateCreateInfo::default()
            .depth_test_enable(desc.depth_format.is_some())
            .depth_write_enable(desc.depth_format.is_some() && desc.depth_write)
            .depth_compare_op(desc.depth_compare);
        if let Some((front, back)) = desc.stencil {
            depth = depth.stencil_test_enable(true).front(front).back(back);
        }
        let blend_attachments: Vec<_> = desc
            .colour_formats
            .iter()
            .map(|_| {
                let b =
                    vk::PipelineColorBlendAttachmentState::default().color_write_mask(vk::ColorComponentFlags::RGBA);
                match desc.blend {
                    Blend::Replace => b,
                    Blend::Add => b
                        .blend_enable(true)
                        .src_color_blend_factor(vk::BlendFactor::ONE)
                        .dst_color_blend_factor(vk::BlendFactor::ONE)
                        .color_blend_op(vk::BlendOp::ADD)
                        .src_alpha_blend_factor(vk::BlendFactor::ONE)
                        .dst_alpha_blend_factor(vk::BlendFactor::ONE)
                        .alpha_blend_op(vk::BlendOp::ADD),
                    Blend::Over => b
                        .blend_enable(true)
                        .src_color_blend_factor(vk::BlendFactor::SRC_ALPHA)
                        .dst_color_blend_factor(vk::BlendFactor::ONE_MINUS_SRC_ALPHA)
                        .color_blend_op(vk::BlendOp::ADD)
                        .src_alpha_blend_factor(vk::BlendFactor::ZERO)
                        .dst_alpha_blend_factor(vk::BlendFactor::ONE)
                        .alpha_blend_op(vk::BlendOp::ADD),
                }
            })
            .collect();
        let blend = vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend_attachments);
        let mut dynamic_states = vec![vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
        if desc.dynamic_stencil_reference {
            dynamic_states.push(vk::DynamicState::STENCIL_REFERENCE);
        }
        let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic_states);
        let stencil_format = if desc.has_stencil() { desc.depth_format } else { None };
        let mut rendering = vk::PipelineRenderingCreateInfo::default()
            .color_attachment_formats(desc.colour_formats)
            .depth_attachment_format(desc.depth_format.unwrap_or(vk::Format::UNDEFINED))
            .stencil_attachment_format(stencil_format.unwrap_or(vk::Format::UNDEFINED));
        let info = vk::GraphicsPipelineCreateInfo::default()
            .stages(&stages)
            .vertex_input_state(&vertex_input)
            .input_assembly_state(&assembly)
            .viewport_state(&viewport)
            .rasterization_state(&raster)
            .multisample_state(&multisample)
            .depth_stencil_state(&depth)
            .color_blend_state(&blend)
            .dynamic_state(&dynamic)
            .layout(layout.raw)
            .push_next(&mut rendering);
        // SAFETY: every referenced struct is alive for the call; modules are destroyed after.
        let result = unsafe { device.raw.create_graphics_pipelines(vk::PipelineCache::null(), &[info], None) };
        unsafe {
            device.raw.destroy_shader_module(vm, None);
            if let Some(fm) = fm {
                device.raw.destroy_shader_module(fm, None);
            }
        }
        let raw = result.map_err(|(_, e)| GpuError::Vulkan(e))?[0];
        commands::set_name(device, raw, name);
        Ok(Self {
            name: name.into(),
            raw,
            bind_point: vk::PipelineBindPoint::GRAPHICS,
            workgroup_size: [1, 1, 1],
            layout,
            device: device.clone(),
        })
    }

    /// Binds the pipeline, its resources and its push constants. Every binding the shaders
    /// declare must be given, with the declared type, and the constants must be the size of
    /// the shader's push-constant block.
    pub fn bind<T: Pod>(
        &self,
        cmd: vk::CommandBuffer,
        resources: &[(u32, Bound)],
        constants: &T,
    ) -> Result<(), GpuError> {
        let d = &self.device;
        let mut image_infos = Vec::new();
        let mut buffer_infos = Vec::new();
        for &(binding, res) in resources {
            let (ty, _) =
                self.layout.bindings.get(&binding).ok_or_else(|| {
                    GpuError::Shader(format!("{}: the shaders declare no binding {binding}", self.name))
                })?;
            match (res, *ty) {
                (Bound::StorageImage(view), vk::DescriptorType::STORAGE_IMAGE) => image_infos.push((
                    binding,
                    vk::DescriptorImageInfo::default().image_view(view).image_layout(vk::ImageLayout::GENERAL),
                )),
                (Bound::SampledImage(view), vk::DescriptorType::SAMPLED_IMAGE) => image_infos.push((
                    binding,
                    vk::DescriptorImageInfo::default()
                        .image_view(view)
                        .image_layout(vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL),
                )),
                (Bound::Sampler(sampler), vk::DescriptorType::SAMPLER) => {
                    image_infos.push((binding, vk::DescriptorImageInfo::default().sampler(sampler)))
                }
                (Bound::StorageBuffer(buf), vk::DescriptorType::STORAGE_BUFFER)
                | (Bound::UniformBuffer(buf), vk::DescriptorType::UNIFORM_BUFFER) => {
                    buffer_infos.push((binding, vk::DescriptorBufferInfo::default().buffer(buf).range(vk::WHOLE_SIZE)))
                }
                (res, ty) => {
                    return Err(GpuError::Shader(format!(
                        "{}: binding {binding} is {ty:?} in the shader, got {res:?}",
                        self.name
                    )))
                }
            }
        }
        if let Some(missing) = self.layout.bindings.keys().find(|b| !resources.iter().any(|r| r.0 == **b)) {
            return Err(GpuError::Shader(format!("{}: binding {missing} was not given a resource", self.name)));
        }
        let size = std::mem::size_of::<T>() as u32;
        let expected = self.layout.push_constants.map_or(0, |p| p.1);
        if size != expected && !(expected == 0 && size == 0) {
            return Err(GpuError::Shader(format!(
                "{}: push constants are {size} bytes, the shader declares {expected}",
                self.name
            )));
        }
        let mut writes = Vec::new();
        // Each write takes the binding's type from the layout (checked against the resource above).
        let type_of = |b: &u32| self.layout.bindings[b].0;
        for (b, info) in &image_infos {
            writes.push(
                vk::WriteDescriptorSet::default()
                    .dst_binding(*b)
                    .descriptor_type(type_of(b))
                    .image_info(std::slice::from_ref(info)),
            );
        }
        for (b, info) in &buffer_infos {
            writes.push(
                vk::WriteDescriptorSet::default()
                    .dst_binding(*b)
                    .descriptor_type(type_of(b))
                    .buffer_info(std::slice::from_ref(info)),
            );
        }
        // SAFETY: `cmd` is recording; the writes match the set layout (checked above).
        unsafe {
            d.raw.cmd_bind_pipeline(cmd, self.bind_point, self.raw);
            if !writes.is_empty() {
                d.push_descriptor.cmd_push_descriptor_set(cmd, self.bind_point, self.layout.raw, 0, &writes);
            }
            if let Some((stages, _)) = self.layout.push_constants {
                d.raw.cmd_push_constants(cmd, self.layout.raw, stages, 0, bytemuck::bytes_of(constants));
            }
        }
        Ok(())
    }

    /// Dispatches enough workgroups to cover `width` x `height` invocations; a grid beyond the
    /// device's work-group counts is an error, and nothing is recorded.
    pub fn dispatch_2d(&self, cmd: vk::CommandBuffer, width: u32, height: u32) -> Result<(), GpuError> {
        let [x, y, _] = self.workgroup_size;
        self.dispatch_groups(cmd, [width.div_ceil(x.max(1)), height.div_ceil(y.max(1)), 1])
    }

    /// Dispatches `groups` work groups, checked against the device's limits.
    pub fn dispatch_groups(&self, cmd: vk::CommandBuffer, groups: [u32; 3]) -> Result<(), GpuError> {
        limits::check_dispatch(&self.device, &self.name, groups)?;
        // SAFETY: the pipeline was bound by `bind` on this command buffer.
        unsafe { self.device.raw.cmd_dispatch(cmd, groups[0], groups[1], groups[2]) };
        Ok(())
    }
}

impl Drop for Pipeline {
    fn drop(&mut self) {
        // SAFETY: pipelines are dropped with the renderer, after the device is idle. The layout
        // is a field and is destroyed after this.
        unsafe { self.device.raw.destroy_pipeline(self.raw, None) };
    }
}
