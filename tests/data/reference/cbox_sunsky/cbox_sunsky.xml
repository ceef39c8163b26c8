<?xml version="1.0" encoding="utf-8"?>
<!-- The shared cbox_gltf.xml (Mitsuba twin of scenes/cbox_glossy/cbox.gltf) plus a sunsky emitter: radcache twin scene.toml. Load after gltfpbr.register(). -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="max_depth" value="8"/>
    <integrator type="path">
        <integer name="max_depth" value="$max_depth"/>
    </integrator>
    <sensor type="perspective">
        <float name="fov" value="39.3077"/>
        <string name="fov_axis" value="y"/>
        <float name="near_clip" value="0.001"/>
        <float name="far_clip" value="100"/>
        <transform name="to_world">
            <lookat origin="0,0,3.9" target="0,0,0" up="0,1,0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="256"/>
            <integer name="height" value="256"/>
            <string name="pixel_format" value="rgb"/>
            <string name="component_format" value="float32"/>
            <rfilter type="box"/>
        </film>
    </sensor>
    <bsdf type="diffuse" id="white"><rgb name="reflectance" value="0.885809,0.698859,0.666422"/></bsdf>
    <bsdf type="diffuse" id="red"><rgb name="reflectance" value="0.570068,0.0430135,0.0443706"/></bsdf>
    <bsdf type="diffuse" id="green"><rgb name="reflectance" value="0.105421,0.37798,0.076425"/></bsdf>
    <bsdf type="gltfpbr" id="gold">
        <rgb name="base_color" value="0.966679,0.802011,0.324121"/>
        <float name="metallic" value="1"/>
        <float name="roughness" value="0.316228"/>
    </bsdf>
    <bsdf type="gltfpbr" id="plastic">
        <rgb name="base_color" value="0.25,0.4,0.7"/>
        <float name="metallic" value="0"/>
        <float name="roughness" value="0.447214"/>
    </bsdf>
    <shape type="ply" id="floor">
        <string name="filename" value="meshes/floor.ply"/>
        <ref id="white"/>
    </shape>
    <shape type="ply" id="ceiling">
        <string name="filename" value="meshes/ceiling.ply"/>
        <ref id="white"/>
    </shape>
    <shape type="ply" id="back">
        <string name="filename" value="meshes/back.ply"/>
        <ref id="white"/>
    </shape>
    <shape type="ply" id="left_red">
        <string name="filename" value="meshes/left_red.ply"/>
        <ref id="red"/>
    </shape>
    <shape type="ply" id="right_green">
        <string name="filename" value="meshes/right_green.ply"/>
        <ref id="green"/>
    </shape>
    <shape type="ply" id="light">
        <string name="filename" value="meshes/light.ply"/>
        <bsdf type="diffuse"><rgb name="reflectance" value="0,0,0"/></bsdf>
        <emitter type="area"><rgb name="radiance" value="18.387,13.9873,6.75357"/></emitter>
    </shape>
    <shape type="ply" id="tall_box">
        <string name="filename" value="meshes/tall_box.ply"/>
        <ref id="plastic"/>
    </shape>
    <shape type="ply" id="sphere">
        <string name="filename" value="meshes/sphere.ply"/>
        <ref id="gold"/>
    </shape>
    <!-- Mitsuba's sunsky is Z-up; to_world maps its +Z to the glTF world's +Y. -->
    <emitter type="sunsky">
        <vector name="sun_direction" x="0.0" y="0.42261826" z="0.90630779"/>
        <float name="turbidity" value="3.0"/>
        <float name="albedo" value="0.3"/>
        <transform name="to_world">
            <rotate x="1" angle="-90"/>
        </transform>
    </emitter>
</scene>
