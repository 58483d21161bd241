/**
 * The figure people read at a glance: a mannequin built from the rig, posed like Rig (same pose
 * API: setPose, jointPosition, bones[b] at the joint turned by R_global_from_limb with twist).
 *
 * Each bone is a tapered limb with a ball joint; the torso is a flattened capsule with a head on
 * top; hands and feet are added where the rig ends; what the rig lacks for a whole person (legs,
 * a forearm below a lone upper arm) is drawn muted in its rest pose, as are rig bones without a
 * sensor. Left is blue, right is orange, the centre is neutral. A soft contact shadow lies on the
 * floor under the figure. Each sensor can be shown on its bone, with the measured gravity vector
 * (the reading in the limb frame: it points down when the estimate is good, and is longer or
 * shorter than 1 g when the frame is unreliable); a limb whose own reading is unreliable is tinted.
 *
 * Cheap to draw (issue 15: a software or tablet rasteriser spends the frame on pixels and draw
 * calls): the light is baked into one small matcap texture (MeshMatcapMaterial: one texture read
 * a pixel, no light loop), the whole figure is one mesh drawn in one call (bakeBody: each
 * vertex moved by its bone and coloured by its limb's tone before each draw), nothing is drawn
 * that another part hides, and the pieces are tessellated for a figure a tablet's height at
 * most (12 sides to a limb, 12 × 8 to a joint's ball: 3 102 triangles on the demo's rig, 7 314
 * before; the rasteriser's threads went from 0.15 to 0.12 cores each and the figure's late
 * frames in the render worker under the throttle from 16-18 % to 5-13 %, with no difference to
 * see at the review page's sizes). The contact shadow is a disc whose vertices carry its
 * darkness (shadowDisc), not a textured square: no texture read a pixel, no empty corners to blend.
 * Measured with bench/review-draw.ts (SwiftShader, 4x CPU throttle), the figure alone: 29 draw
 * calls with MeshStandardMaterial and four lights 83 ms between frames, Lambert 50 ms, unlit 33 ms.
 */
import {
  ArrowHelper,
  Box3,
  BoxGeometry,
  BufferGeometry,
  CapsuleGeometry,
  Color,
  CylinderGeometry,
  DataTexture,
  Float32BufferAttribute,
  Group,
  DynamicDrawUsage,
  LinearFilter,
  Matrix4,
  Mesh,
  MeshBasicMaterial,
  MeshMatcapMaterial,
  Object3D,
  SphereGeometry,
  Vector3,
} from 'three';
import { mergeGeometries } from 'three/examples/jsm/utils/BufferGeometryUtils.js';
import { RELIABLE_THRESHOLD, reliability } from '../mocap/reliability';
import { poseFrame } from './pose';
import type { RigSpec } from './Rig';

const _v = new Vector3();
const _w = new Vector3();
const _min = new Vector3();
const _max = new Vector3();
const _m = new Matrix4();
const _inverse = new Matrix4();
const HIGHLIGHT = new Color(0xffffff);

export type Side = 'left' | 'right' | 'centre';

export const SIDE_COLORS: Record<Side, number> = {
  left: 0x3d8bfd,
  right: 0xf08c2e,
  centre: 0xc9ced6,
};
const MUTED = new Color(0x7b818c);
const UNRELIABLE = new Color(0xe5484d);
const JOINT = 0xe9ecef;

/** Which side a bone is on, from its name (left_upper_arm, upper_arm_l, LeftArm, ...). */
export function sideOf(name: string): Side {
  const n = name.toLowerCase();
  if (/(^|_|\b)l(_|$)|left/.test(n)) return 'left';
  if (/(^|_|\b)r(_|$)|right/.test(n)) return 'right';
  return 'centre';
}

type Kind = 'torso' | 'head' | 'upper' | 'lower' | 'hand' | 'foot' | 'other';

function kindOf(name: string, isRoot: boolean, lengthM: number): Kind {
  const n = name.toLowerCase();
  if (/hand|wrist|palm/.test(n)) return 'hand';
  if (/foot|toe|ankle/.test(n)) return 'foot';
  if (/head|neck/.test(n)) return 'head';
  if (/fore|shin|calf|lower/.test(n)) return 'lower';
  if (/upper|arm|thigh|leg/.test(n)) return 'upper';
  if (/torso|spine|chest|pelvis|hip|back|body/.test(n) || (isRoot && lengthM > 0.35))
    return 'torso';
  return 'other';
}

/** The radius (m) of the ball at a bone's joint, by the bone's kind (a little wider than it). */
function jointRadius(kind: Kind): number {
  return kind === 'torso' ? 0.06 : radii(kind)[0] * 1.05;
}

/** Radii (m) at the joint and at the end of a limb of this kind. */
function radii(kind: Kind): [number, number] {
  switch (kind) {
    case 'upper':
      return [0.05, 0.04];
    case 'lower':
      return [0.04, 0.03];
    case 'hand':
      return [0.03, 0.025];
    case 'foot':
      return [0.04, 0.035];
    default:
      return [0.045, 0.035];
  }
}

/**
 * A soft round shadow on the floor, radius 0.5 (the size of a unit square's inscribed disc): a fan
 * of rings whose vertices carry the darkness, (1 − r)^1.6 of the centre's, in their colour's
 * alpha. A software rasteriser blends it without a texture read a pixel and without the square's
 * empty corners (the same shadow as a textured 1 × 1 plane cost the render worker's figure
 * 4-5 % of its frames a vsync late under the 4× throttle; see the class's note).
 */
function shadowDisc(rings = 5, sides = 28): BufferGeometry {
  const position: number[] = [0, 0, 0];
  const color: number[] = [0, 0, 0, 1];
  for (let k = 1; k <= rings; k++) {
    const r = k / rings;
    const a = Math.pow(1 - r, 1.6);
    for (let j = 0; j < sides; j++) {
      const t = (2 * Math.PI * j) / sides;
      position.push(0.5 * r * Math.cos(t), 0.5 * r * Math.sin(t), 0);
      color.push(0, 0, 0, a);
    }
  }
  const index: number[] = [];
  for (let j = 0; j < sides; j++) index.push(0, 1 + j, 1 + ((j + 1) % sides));
  for (let k = 1; k < rings; k++) {
    const a0 = 1 + (k - 1) * sides;
    const b0 = 1 + k * sides;
    for (let j = 0; j < sides; j++) {
      const j1 = (j + 1) % sides;
      index.push(a0 + j, b0 + j, b0 + j1, a0 + j, b0 + j1, a0 + j1);
    }
  }
  const g = new BufferGeometry();
  g.setAttribute('position', new Float32BufferAttribute(position, 3));
  g.setAttribute('color', new Float32BufferAttribute(color, 4));
  g.setIndex(index);
  return g;
}

/**
 * The studio light the figure is lit by, baked into a matcap (view-space normal to brightness,
 * linear, multiplied by the material's colour): a key light from the upper left front, a soft
 * fill, a cool rim at the silhouette and a small highlight. Made without a 2D canvas.
 */
function matcapTexture(size = 64): DataTexture {
  const data = new Uint8Array(4 * size * size);
  const [lx, ly, lz] = [-0.45, 0.6, 0.66]; // key light direction (view space), unit
  const [hx, hy, hz] = [-0.22, 0.3, 0.93]; // half vector towards the viewer, unit
  for (let row = 0; row < size; row++)
    for (let col = 0; col < size; col++) {
      const x = ((col + 0.5) / size) * 2 - 1;
      const y = ((row + 0.5) / size) * 2 - 1; // row 0 is the bottom (v = 0)
      const r2 = Math.min(x * x + y * y, 1);
      const z = Math.sqrt(1 - r2);
      const key = Math.max(0, x * lx + y * ly + z * lz);
      const fill = 0.5 + 0.5 * y; // sky above, ground below
      const rim = Math.pow(1 - z, 3);
      const spec = Math.pow(Math.max(0, x * hx + y * hy + z * hz), 40);
      const v = 0.16 + 0.78 * key + 0.2 * fill;
      const o = 4 * (row * size + col);
      data[o] = Math.round(255 * Math.min(1, v + 0.25 * spec + 0.12 * rim));
      data[o + 1] = Math.round(255 * Math.min(1, v + 0.25 * spec + 0.16 * rim));
      data[o + 2] = Math.round(255 * Math.min(1, v + 0.25 * spec + 0.3 * rim));
      data[o + 3] = 255;
    }
  const t = new DataTexture(data, size, size);
  t.magFilter = LinearFilter;
  t.minFilter = LinearFilter;
  t.needsUpdate = true;
  return t;
}

interface Limb {
  material: MeshMatcapMaterial;
  base: Color;
  muted: boolean;
}

export interface MannequinOptions {
  /** Per bone: whether it carries a (calibrated) sensor; bones without one are drawn muted. */
  hasSensor?: readonly boolean[];
}

export class Mannequin extends Group {
  readonly spec: RigSpec;
  /** One per rig bone: at its joint, turned by its R_global_from_limb (as Rig's bones). */
  readonly bones: Object3D[] = [];
  /** One per rig bone, at its joint (placed by setPose; its ball is drawn in the body). */
  readonly joints: Object3D[] = [];
  /** The figure (its pieces and joints' balls) in one draw call (bakeBody). */
  readonly body: Mesh;
  /** What the body's vertices are made of: `poseBody` moves them by their parts. */
  private readonly bodyShape = {
    parts: [] as Object3D[],
    tones: [] as MeshMatcapMaterial[],
    partOf: new Uint16Array(0),
    toneOf: new Uint16Array(0),
    rest: new Float32Array(0),
    restNormal: new Float32Array(0),
    /** The parts' matrices and the tones' colours as last written (NaN: not yet). */
    matrices: new Float32Array(0),
    colors: new Float32Array(0),
  };
  readonly sides: Side[];
  /** Per bone: the reliability of its own reading at the posed frame (1 when unknown). */
  readonly boneReliability: Float32Array;
  /** The floor shadow (under the figure, at z = 0). */
  readonly shadow: Mesh;
  readonly sensors: (Mesh | null)[] = [];
  readonly gravity: (ArrowHelper | null)[] = [];
  private readonly limbs: Limb[] = []; // one per bone (rest-pose extras have their own)
  private readonly legs = new Group();
  private readonly geometries: BufferGeometry[] = [];
  private readonly materials: (MeshMatcapMaterial | MeshBasicMaterial)[] = [];
  private readonly matcap = matcapTexture();
  private highlighted = -1;
  /**
   * Bumped whenever the look changes other than by the pose (a tint, sensors shown, a gravity
   * arrow turned): the viewport draws again only when the pose or this changed.
   */
  appearance = 0;
  private tintedMask = new Uint8Array(0);
  private readonly gravityShown: Float64Array; // the arrows' vectors as drawn, per bone
  readonly R: Float64Array; // R_global_from_limb per bone, row-major (pose.ts)
  private readonly torso: number;
  /** Per bone: whether it carries a sensor (as given; the render worker builds the same figure). */
  readonly hasSensor: readonly boolean[];
  private legLengthM = 0;
  readonly start: Float64Array;
  readonly end: Float64Array;

  constructor(spec: RigSpec, options: MannequinOptions = {}) {
    super();
    this.spec = spec;
    const B = spec.names.length;
    this.hasSensor = options.hasSensor ?? spec.names.map(() => true);
    this.R = new Float64Array(9 * B);
    this.start = new Float64Array(3 * B);
    this.end = new Float64Array(3 * B);
    this.boneReliability = new Float32Array(B).fill(1);
    this.gravityShown = new Float64Array(3 * B);
    this.sides = spec.names.map(sideOf);
    const jointGeometry = this.keep(new SphereGeometry(1, 12, 8));
    const sensorGeometry = this.keep(new BoxGeometry(0.045, 0.035, 0.018));
    const sensorMaterial = this.material(0x2b2f36);
    const jointMaterial = this.material(JOINT);
    const children = new Array<number>(B).fill(0);
    for (let b = 0; b < B; b++) {
      const p = spec.parents[b] as number;
      if (p >= 0) children[p] = (children[p] as number) + 1;
    }
    const kinds = spec.names.map((n, b) =>
      kindOf(n, spec.parents[b] === -1, spec.lengthM[b] as number),
    );
    this.torso = kinds.indexOf('torso');
    for (let b = 0; b < B; b++) {
      const name = spec.names[b] as string;
      const L = spec.lengthM[b] as number;
      const kind = kinds[b] as Kind;
      const muted = !this.hasSensor[b];
      const limb = this.limb(this.sides[b] as Side, muted);
      this.limbs.push(limb);
      const bone = new Group();
      bone.name = name;
      this.bones.push(bone);
      this.add(bone);
      if (kind === 'torso') this.buildTorso(bone, L, limb.material);
      else if (kind === 'hand') this.buildHand(bone, L, limb.material);
      else if (kind === 'foot') this.buildFoot(bone, L, limb.material);
      else if (kind === 'head') this.buildHead(bone, L, limb.material, 0);
      else {
        // a child's joint ball, at its end with no offset and as wide, covers the limb's end
        // (its discs stay: the sensor wizard's highlight widens a limb past its balls)
        const r1 = radii(kind)[1];
        const covered = spec.parents.some(
          (p, c) =>
            p === b &&
            Math.hypot(...[0, 1, 2].map((k) => (spec.offsetM[3 * c + k] as number) ?? 0)) < 1e-6 &&
            jointRadius(kinds[c] as Kind) >= r1,
        );
        this.buildLimb(bone, L, radii(kind), limb.material, { endBall: !covered });
      }
      const joint = new Object3D();
      joint.scale.setScalar(jointRadius(kind));
      this.joints.push(joint);
      // what the rig lacks: a head on the torso, forearms and hands at the arms' ends
      if (kind === 'torso' && !kinds.includes('head')) this.buildHead(bone, L, limb.material, L);
      if (children[b] === 0) {
        const side = this.sides[b] as Side;
        if (kind === 'upper' && /arm/.test(name.toLowerCase())) {
          const rest = this.limb(side, true);
          const fore = new Group();
          fore.position.set(L, 0, 0);
          this.buildLimb(fore, 0.26, radii('lower'), rest.material, { open: true });
          const hand = new Group();
          hand.position.set(0.26, 0, 0);
          this.buildHand(hand, 0.17, rest.material);
          fore.add(hand);
          bone.add(fore);
        } else if (kind === 'lower' && /arm/.test(name.toLowerCase())) {
          const rest = this.limb(side, true);
          const hand = new Group();
          hand.position.set(L, 0, 0);
          this.buildHand(hand, 0.17, rest.material);
          bone.add(hand);
        }
      }
      // the sensor on its bone, and its measured gravity (hidden until asked for)
      if (this.hasSensor[b] && kind !== 'torso') {
        const s = new Mesh(sensorGeometry, sensorMaterial);
        s.position.set(0.55 * L, 0, radii(kind)[0] + 0.01);
        s.visible = false;
        bone.add(s);
        this.sensors.push(s);
      } else if (this.hasSensor[b]) {
        const s = new Mesh(sensorGeometry, sensorMaterial);
        s.position.set(0.5 * L, 0, -0.075);
        s.visible = false;
        bone.add(s);
        this.sensors.push(s);
      } else this.sensors.push(null);
      if (this.hasSensor[b]) {
        const arrow = new ArrowHelper(
          new Vector3(0, 0, -1),
          new Vector3(),
          0.25,
          0x2ec27e,
          0.05,
          0.03,
        );
        arrow.visible = false;
        (this.sensors[b] as Mesh).add(arrow);
        this.gravity.push(arrow);
      } else this.gravity.push(null);
    }
    // no legs in the rig: muted legs in rest pose from the hips to the floor
    const hasLegs = kinds.some(
      (k, b) => (k === 'upper' || k === 'lower') && /leg|thigh|shin/.test(spec.names[b] as string),
    );
    if (!hasLegs && this.torso >= 0) this.buildLegs();
    const shadowMaterial = new MeshBasicMaterial({
      color: 0xffffff,
      vertexColors: true,
      transparent: true,
      depthWrite: false,
      opacity: 0.55,
    });
    this.materials.push(shadowMaterial);
    this.shadow = new Mesh(this.keep(shadowDisc()), shadowMaterial);
    this.shadow.position.z = 0.002;
    this.shadow.renderOrder = -1;
    this.add(this.shadow);
    // one matrix update for every part: baking one group's pieces moves nothing in another's
    this.updateMatrixWorld(true);
    // the joints are objects of the figure (placed by setPose), so their matrices are the
    // scene's, as the bones' are, and the body's balls move with them
    for (const j of this.joints) this.add(j);
    const holders: Object3D[] = [...this.bones];
    if (this.legs.children.length > 0) holders.push(this.legs);
    this.body = this.bakeBody(holders, jointGeometry, jointMaterial);
    this.freezeStatic();
  }

  /**
   * The whole figure in one draw call: every bone's merged pieces, the rest-pose legs and the
   * joints' balls in one geometry. Each vertex keeps its place and normal in its part's frame
   * (the bone, the legs or the joint that moves it) and its tone (the limb material whose colour
   * the tint changes); before each draw `poseBody` moves the vertices by their parts' world
   * matrices and colours them by their tones, here and in the render worker alike (its scene
   * has the same objects; SceneMirror mirrors the tones through `userData.mirrorMaterials`).
   * A software rasteriser pays for each draw call as well as for the pixels: in an A/B under
   * the 4x throttle with a third of a core of other load, one call for the figure instead of
   * ten took SwiftShader's threads from 0.13 to 0.10 cores each and the figure's late frames
   * from 5-7 % to 3-5 % (with the figure left out: 3-5 %). Moving the vertices in the vertex
   * shader instead (a matrix per part in a uniform array) cost SwiftShader more than it saved.
   */
  private bakeBody(
    holders: Object3D[],
    jointGeometry: BufferGeometry,
    jointMaterial: MeshMatcapMaterial,
  ): Mesh {
    const pieces: { part: number; geometry: BufferGeometry; tone: MeshMatcapMaterial }[] = [];
    const parts: Object3D[] = [...holders, ...this.joints];
    holders.forEach((h, k) => {
      // every fixed piece under the part (its rest-pose forearm and hand too), in its frame;
      // sensors (shown on demand) stay meshes of their own
      _inverse.copy(h.matrixWorld).invert();
      const meshes: Mesh[] = [];
      const visit = (o: Object3D) => {
        for (const c of o.children) {
          if (this.sensors.includes(c as Mesh)) continue;
          if (c instanceof Mesh && c.material instanceof MeshMatcapMaterial) meshes.push(c);
          visit(c);
        }
      };
      visit(h);
      for (const c of meshes) {
        pieces.push({
          part: k,
          geometry: (c.geometry as BufferGeometry)
            .clone()
            .applyMatrix4(_m.multiplyMatrices(_inverse, c.matrixWorld)),
          tone: c.material as MeshMatcapMaterial,
        });
        c.removeFromParent();
        const i = this.geometries.indexOf(c.geometry as BufferGeometry);
        if (i >= 0) (this.geometries.splice(i, 1)[0] as BufferGeometry).dispose();
      }
      // the groups that only held pieces (a rest-pose forearm, a hip) are empty now
      const empty: Object3D[] = [];
      h.traverse((o) => {
        if (o !== h && !(o instanceof Mesh) && o.children.length === 0) empty.push(o);
      });
      for (const o of empty) o.removeFromParent();
    });
    this.joints.forEach((_, b) =>
      pieces.push({
        part: holders.length + b,
        geometry: jointGeometry.clone(),
        tone: jointMaterial,
      }),
    );
    const tones = [...new Set(pieces.map((p) => p.tone))];
    const partOf: number[] = [];
    const toneOf: number[] = [];
    const geometries = pieces.map(({ part, geometry, tone }) => {
      for (const name of Object.keys(geometry.attributes))
        if (name !== 'position' && name !== 'normal') geometry.deleteAttribute(name);
      const n = geometry.getAttribute('position').count;
      for (let i = 0; i < n; i++) {
        partOf.push(part);
        toneOf.push(tones.indexOf(tone));
      }
      return geometry;
    });
    const merged = mergeGeometries(geometries) as BufferGeometry;
    for (const g of geometries) g.dispose();
    const n = merged.getAttribute('position').count;
    const body = this.bodyShape;
    body.parts = parts;
    body.tones = tones;
    body.partOf = Uint16Array.from(partOf);
    body.toneOf = Uint16Array.from(toneOf);
    body.rest = Float32Array.from(merged.getAttribute('position').array);
    body.restNormal = Float32Array.from(merged.getAttribute('normal').array);
    body.matrices = new Float32Array(16 * parts.length).fill(NaN);
    body.colors = new Float32Array(3 * tones.length).fill(NaN);
    const position = new Float32BufferAttribute(new Float32Array(3 * n), 3);
    const normal = new Float32BufferAttribute(new Float32Array(3 * n), 3);
    const color = new Float32BufferAttribute(new Float32Array(3 * n), 3);
    for (const a of [position, normal]) a.setUsage(DynamicDrawUsage);
    merged.setAttribute('position', position);
    merged.setAttribute('normal', normal);
    merged.setAttribute('color', color);
    const material = new MeshMatcapMaterial({
      color: 0xffffff,
      matcap: this.matcap,
      vertexColors: true,
    });
    this.materials.push(material);
    const mesh = new Mesh(this.keep(merged), material);
    mesh.name = 'figure';
    mesh.frustumCulled = false; // its vertices move each frame; the figure is always in view
    mesh.userData.mirrorMaterials = tones;
    mesh.onBeforeRender = () => this.poseBody();
    this.add(mesh);
    return mesh;
  }

  /**
   * The body's vertices where their parts are now, coloured as their tones are now (before each
   * draw; what has not changed since the last is not written again). Allocates nothing.
   */
  poseBody(): void {
    const body = this.bodyShape;
    const mesh = this.body;
    const g = mesh.geometry as BufferGeometry;
    _inverse.copy(mesh.matrixWorld).invert();
    let moved = false;
    const M = body.matrices;
    for (let k = 0; k < body.parts.length; k++) {
      _m.multiplyMatrices(_inverse, (body.parts[k] as Object3D).matrixWorld);
      const e = _m.elements;
      for (let j = 0; j < 16; j++) {
        if (M[16 * k + j] !== e[j]) {
          moved = true;
          M[16 * k + j] = e[j] as number;
        }
      }
    }
    if (moved) {
      const pos = g.getAttribute('position') as Float32BufferAttribute;
      const nrm = g.getAttribute('normal') as Float32BufferAttribute;
      const p = pos.array as Float32Array;
      const q = nrm.array as Float32Array;
      const { rest, restNormal, partOf } = body;
      for (let i = 0; i < partOf.length; i++) {
        const o = 16 * (partOf[i] as number);
        const x = rest[3 * i] as number;
        const y = rest[3 * i + 1] as number;
        const z = rest[3 * i + 2] as number;
        p[3 * i] =
          (M[o] as number) * x +
          (M[o + 4] as number) * y +
          (M[o + 8] as number) * z +
          (M[o + 12] as number);
        p[3 * i + 1] =
          (M[o + 1] as number) * x +
          (M[o + 5] as number) * y +
          (M[o + 9] as number) * z +
          (M[o + 13] as number);
        p[3 * i + 2] =
          (M[o + 2] as number) * x +
          (M[o + 6] as number) * y +
          (M[o + 10] as number) * z +
          (M[o + 14] as number);
        // a part's matrix turns and scales evenly (the joints' balls, the wizard's highlight):
        // its 3 × 3 turns the normal (the fragment shader normalises it)
        const a = restNormal[3 * i] as number;
        const b = restNormal[3 * i + 1] as number;
        const c = restNormal[3 * i + 2] as number;
        q[3 * i] = (M[o] as number) * a + (M[o + 4] as number) * b + (M[o + 8] as number) * c;
        q[3 * i + 1] =
          (M[o + 1] as number) * a + (M[o + 5] as number) * b + (M[o + 9] as number) * c;
        q[3 * i + 2] =
          (M[o + 2] as number) * a + (M[o + 6] as number) * b + (M[o + 10] as number) * c;
      }
      pos.needsUpdate = true;
      nrm.needsUpdate = true;
    }
    let tinted = false;
    const C = body.colors;
    for (let t = 0; t < body.tones.length; t++) {
      const c = (body.tones[t] as MeshMatcapMaterial).color;
      if (C[3 * t] !== c.r || C[3 * t + 1] !== c.g || C[3 * t + 2] !== c.b) {
        tinted = true;
        C[3 * t] = c.r;
        C[3 * t + 1] = c.g;
        C[3 * t + 2] = c.b;
      }
    }
    if (tinted) {
      const col = g.getAttribute('color') as Float32BufferAttribute;
      const a = col.array as Float32Array;
      const { toneOf } = body;
      for (let i = 0; i < toneOf.length; i++) {
        const t = 3 * (toneOf[i] as number);
        a[3 * i] = C[t] as number;
        a[3 * i + 1] = C[t + 1] as number;
        a[3 * i + 2] = C[t + 2] as number;
      }
      col.needsUpdate = true;
    }
  }

  /** The colours the body draws bone b's own pieces in (its limb's, and any rest-pose part's). */
  drawnColors(b: number): Color[] {
    const body = this.bodyShape;
    const k = body.parts.indexOf(this.bones[b] as Object3D);
    const seen = new Set<number>();
    for (let i = 0; i < body.partOf.length; i++)
      if (body.partOf[i] === k) seen.add(body.toneOf[i] as number);
    return [...seen].map((t) => (body.tones[t] as MeshMatcapMaterial).color);
  }

  /**
   * The vertices a part (a bone, the legs, a joint) moves, where and in what colour the body
   * draws them now (after `poseBody`), world frame.
   */
  drawnVertices(part: Object3D): { at: Vector3; color: Color }[] {
    const body = this.bodyShape;
    const k = body.parts.indexOf(part);
    const g = this.body.geometry as BufferGeometry;
    const p = g.getAttribute('position');
    const c = g.getAttribute('color');
    const out: { at: Vector3; color: Color }[] = [];
    for (let i = 0; i < body.partOf.length; i++)
      if (body.partOf[i] === k)
        out.push({
          at: new Vector3().fromBufferAttribute(p, i).applyMatrix4(this.body.matrixWorld),
          color: new Color(c.getX(i), c.getY(i), c.getZ(i)),
        });
    return out;
  }

  /**
   * Parts fixed to their bone (limb shapes, head, hands, the muted rest-pose parts, sensors)
   * keep their local matrix: three.js recomposes only what setPose moves, per frame.
   */
  private freezeStatic(): void {
    const posed = new Set<Object3D>([this, ...this.bones, ...this.joints, this.legs, this.shadow]);
    this.traverse((o) => {
      if (posed.has(o) || o instanceof ArrowHelper || o.parent instanceof ArrowHelper) return;
      o.updateMatrix();
      o.matrixAutoUpdate = false;
    });
  }

  private keep<T extends BufferGeometry>(g: T): T {
    this.geometries.push(g);
    return g;
  }

  private material(color: number | Color): MeshMatcapMaterial {
    const m = new MeshMatcapMaterial({ color, matcap: this.matcap });
    this.materials.push(m);
    return m;
  }

  private limb(side: Side, muted: boolean): Limb {
    const base = new Color(SIDE_COLORS[side]);
    if (muted) base.lerp(MUTED, 0.7);
    return { material: this.material(base), base, muted };
  }

  /**
   * A tapered limb from the joint along +x, with a ball at its end. Nothing hidden is drawn
   * (a software rasteriser pays for every triangle, seen or not): `open` leaves out the
   * cylinder's two discs where a ball at each end covers them (a ball at least as wide as the
   * limb there: the rest-pose forearm and shins), `endBall` false leaves out the end's ball
   * where the next bone's joint ball covers it (the unit test's rig, an arm with its hand: 3 352
   * triangles before, 3 040 now; the hour take's, as the renderer counts them, 3 064).
   */
  private buildLimb(
    parent: Object3D,
    L: number,
    [r0, r1]: [number, number],
    material: MeshMatcapMaterial,
    { open = false, endBall = true }: { open?: boolean; endBall?: boolean } = {},
  ): void {
    if (L <= 0) return;
    const g = this.keep(new CylinderGeometry(r1, r0, L, 12, 1, open));
    g.rotateZ(-Math.PI / 2); // the cylinder's +y to +x: its top (r1) at the limb's end
    g.translate(L / 2, 0, 0);
    parent.add(new Mesh(g, material));
    if (!endBall) return;
    const cap = this.keep(new SphereGeometry(r1, 10, 7));
    cap.translate(L, 0, 0);
    parent.add(new Mesh(cap, material));
  }

  private buildTorso(parent: Object3D, L: number, material: MeshMatcapMaterial): void {
    const r = 0.14;
    const g = this.keep(new CapsuleGeometry(r, Math.max(L - 2 * r, 0.01), 4, 14));
    g.rotateZ(-Math.PI / 2);
    g.scale(1, 1, 0.6); // flatter front to back (limb z)
    g.translate(L / 2, 0, 0);
    parent.add(new Mesh(g, material));
  }

  private buildHead(parent: Object3D, L: number, material: MeshMatcapMaterial, at: number): void {
    const neck = this.keep(new CylinderGeometry(0.045, 0.05, 0.09, 10));
    neck.rotateZ(-Math.PI / 2);
    neck.translate(at + 0.03, 0, 0);
    parent.add(new Mesh(neck, material));
    const head = this.keep(new SphereGeometry(0.105, 16, 11));
    head.scale(1.15, 0.9, 1);
    head.translate(at + (at > 0 ? 0.17 : L / 2), 0, 0);
    parent.add(new Mesh(head, material));
  }

  private buildHand(parent: Object3D, L: number, material: MeshMatcapMaterial): void {
    const len = Math.max(L, 0.12);
    const g = this.keep(new SphereGeometry(1, 10, 8));
    g.scale(len / 2, 0.045, 0.02); // a flat mitt along the bone
    g.translate(len / 2, 0, 0);
    parent.add(new Mesh(g, material));
  }

  private buildFoot(parent: Object3D, L: number, material: MeshMatcapMaterial): void {
    const g = this.keep(new BoxGeometry(Math.max(L, 0.2), 0.09, 0.06));
    g.translate(Math.max(L, 0.2) / 2, 0, 0);
    parent.add(new Mesh(g, material));
  }

  /** Legs hanging from the hips to the floor (rest pose), as children of this.legs. */
  private buildLegs(): void {
    const thigh = 0.46;
    const shin = 0.44;
    for (const side of ['left', 'right'] as const) {
      const limb = this.limb(side, true);
      const hip = new Group();
      hip.position.set(0, side === 'left' ? 0.095 : -0.095, 0);
      hip.rotation.y = Math.PI / 2; // +x (the bone) to −z: down
      this.buildLimb(hip, thigh, [0.07, 0.05], limb.material);
      const knee = new Group();
      knee.position.set(thigh, 0, 0);
      this.buildLimb(knee, shin, [0.05, 0.038], limb.material, { open: true }); // in the knee's ball
      hip.add(knee);
      const foot = new Mesh(this.keep(new BoxGeometry(0.07, 0.09, 0.24)), limb.material);
      foot.position.set(thigh + shin + 0.02, 0, 0.07); // toes forward: the torso's −z is its front
      hip.add(foot);
      this.legs.add(hip);
    }
    this.legLengthM = thigh + shin + 0.05;
    this.add(this.legs);
  }

  /**
   * Pose from quaternions (x, y, z, w per bone at 4·(frame·B + b), without twist) and each
   * joint's twist in radians; `reliable` false tints every limb (no per-bone reading known).
   * Allocates nothing.
   */
  setPose(quat: Float32Array, frame: number, twistRad: ArrayLike<number>, reliable = true): void {
    // feet on the ground where the session says so (Rig does the same): the lowest joint
    // touches z = 0, and the shadow lies under it
    poseFrame(quat, frame, twistRad, this.spec, Boolean(this.spec.ground), this);
    this.boneReliability.fill(reliable ? 1 : 0); // setReadings refines it per limb
    this.placeLegs();
    this.tint();
    this.placeShadow();
  }

  /**
   * The readings of one frame (columns[3·s + k], g) for the sensor bones: each bone's own
   * reliability (tints it when unreliable) and, if shown, its gravity arrow. Call after setPose.
   */
  setReadings(
    columns: readonly ArrayLike<number>[],
    frame: number,
    bones: readonly { sensor: number; R_limb_from_sensor: ArrayLike<number> }[],
  ): void {
    for (let b = 0; b < this.bones.length; b++) {
      const bone = bones[b];
      if (!bone || bone.sensor < 0) {
        this.boneReliability[b] = 1;
        continue;
      }
      const x = columns[3 * bone.sensor]?.[frame] ?? 0;
      const y = columns[3 * bone.sensor + 1]?.[frame] ?? 0;
      const z = columns[3 * bone.sensor + 2]?.[frame] ?? 1;
      this.boneReliability[b] = reliability(x, y, z);
      const arrow = this.gravity[b];
      if (arrow?.visible) {
        const R = bone.R_limb_from_sensor;
        _v.set(
          (R[0] as number) * x + (R[1] as number) * y + (R[2] as number) * z,
          (R[3] as number) * x + (R[4] as number) * y + (R[5] as number) * z,
          (R[6] as number) * x + (R[7] as number) * y + (R[8] as number) * z,
        );
        const len = _v.length();
        const g = this.gravityShown;
        const same = g[3 * b] === _v.x && g[3 * b + 1] === _v.y && g[3 * b + 2] === _v.z;
        if (len > 1e-6 && !same) {
          g[3 * b] = _v.x;
          g[3 * b + 1] = _v.y;
          g[3 * b + 2] = _v.z;
          arrow.setDirection(_v.divideScalar(len));
          arrow.setLength(0.25 * len, 0.05, 0.03);
          this.appearance++;
        }
      }
    }
    this.tint();
  }

  /** Show each sensor on its bone, and optionally its measured gravity. */
  showSensors(sensors: boolean, gravity = false): void {
    for (const s of this.sensors) if (s) s.visible = sensors || gravity;
    for (const a of this.gravity) if (a) a.visible = gravity;
    this.appearance++;
  }

  /** Bones tinted now (their reading unreliable at the posed frame). */
  tintedBones(): number[] {
    const out: number[] = [];
    for (let b = 0; b < this.bones.length; b++)
      if ((this.boneReliability[b] as number) < RELIABLE_THRESHOLD) out.push(b);
    return out;
  }

  private tint(): void {
    if (this.tintedMask.length !== this.bones.length)
      this.tintedMask = new Uint8Array(this.bones.length).fill(2);
    for (let b = 0; b < this.bones.length; b++) {
      const limb = this.limbs[b] as Limb;
      const bad = (this.boneReliability[b] as number) < RELIABLE_THRESHOLD;
      const state = (bad ? 1 : 0) | (b === this.highlighted ? 4 : 0);
      if (state === this.tintedMask[b]) continue;
      this.tintedMask[b] = state;
      this.appearance++;
      limb.material.color.copy(limb.base);
      if (bad) limb.material.color.lerp(UNRELIABLE, 0.8);
      if (b === this.highlighted) limb.material.color.lerp(HIGHLIGHT, 0.3);
    }
  }

  private placeLegs(): void {
    if (this.torso < 0 || this.legs.children.length === 0) return;
    const t = this.torso;
    const s = 3 * t;
    // the hips at the torso's start; legs hang straight, turned with the torso's heading
    this.legs.position.set(
      this.start[s] as number,
      this.start[s + 1] as number,
      this.start[s + 2] as number,
    );
    const r = 9 * t;
    // the torso's left (limb y) on the floor
    const yaw = Math.atan2(this.R[r + 4] as number, this.R[r + 1] as number) - Math.PI / 2;
    this.legs.rotation.set(0, 0, Number.isFinite(yaw) ? yaw : 0);
  }

  private placeShadow(): void {
    this.bounds(_min, _max);
    const cx = (_min.x + _max.x) / 2;
    const cy = (_min.y + _max.y) / 2;
    const size = Math.max(_max.x - _min.x, _max.y - _min.y, 0.3) + 0.35;
    const lift = Math.max(_min.z, 0);
    this.shadow.position.set(cx, cy, 0.002);
    this.shadow.scale.set(size * (1 + lift), size * (1 + lift), 1);
    (this.shadow.material as MeshBasicMaterial).opacity = 0.55 / (1 + 3 * lift);
  }

  /** The figure's joints and ends (legs and head included, roughly), into min and max. */
  bounds(min: Vector3, max: Vector3): void {
    min.set(Infinity, Infinity, Infinity);
    max.set(-Infinity, -Infinity, -Infinity);
    for (let b = 0; b < this.bones.length; b++) {
      for (const p of [this.start, this.end]) {
        _w.set(p[3 * b] as number, p[3 * b + 1] as number, p[3 * b + 2] as number);
        min.min(_w);
        max.max(_w);
      }
    }
    if (this.torso >= 0) {
      const s = 3 * this.torso;
      // head above the torso's end
      _w.set(this.end[s] as number, this.end[s + 1] as number, (this.end[s + 2] as number) + 0.28);
      max.max(_w);
      if (this.legLengthM > 0) {
        _w.set(
          this.start[s] as number,
          this.start[s + 1] as number,
          (this.start[s + 2] as number) - this.legLengthM,
        );
        min.min(_w);
      }
    }
    if (!Number.isFinite(min.x)) {
      min.set(-0.3, -0.3, 0);
      max.set(0.3, 0.3, 1.8);
    }
  }

  /** The figure's box (for framing the camera). */
  box(out: Box3): Box3 {
    this.bounds(out.min, out.max);
    return out;
  }

  /** The joint (start) of bone b, into out. */
  jointPosition(b: number, out: Vector3): Vector3 {
    return out.set(
      this.start[3 * b] as number,
      this.start[3 * b + 1] as number,
      this.start[3 * b + 2] as number,
    );
  }

  /** Highlight one bone (sensor assignment: the limb being wiggled), or none. */
  highlight(b: number | null): void {
    this.highlighted = b ?? -1;
    this.bones.forEach((m, i) => m.scale.setScalar(i === b ? 1.25 : 1));
    this.tint();
  }

  override dispose(): void {
    for (const g of this.geometries) g.dispose();
    for (const m of this.materials) m.dispose();
    for (const a of this.gravity) a?.dispose();
    this.matcap.dispose();
    this.removeFromParent();
  }
}
