/**
 * Framing the figure: the camera distance at which a box fills the view, named views (front,
 * side, top) one tap away, and following the figure as it moves (the target and the camera move
 * by the same step, so the user's orbit is kept). z is up; the figure faces +x when untwisted.
 */
import { Box3, PerspectiveCamera, Vector3 } from 'three';

export type ViewName = 'front' | 'side' | 'top';

const _centre = new Vector3();
const _size = new Vector3();
const _dir = new Vector3();
const _step = new Vector3();

/** Direction from the target to the camera, per view (a touch off the axis for top). */
export const VIEW_DIRECTIONS: Record<
  ViewName | 'three-quarter',
  readonly [number, number, number]
> = {
  front: [1, 0, 0.08],
  side: [0, -1, 0.08],
  top: [0.001, 0, 1],
  'three-quarter': [0.75, -0.9, 0.45],
};

/** The distance from the box's centre at which its bounding sphere fits the view, with margin. */
export function fitDistance(camera: PerspectiveCamera, box: Box3, margin = 1.3): number {
  box.getSize(_size);
  const radius = 0.5 * _size.length();
  const vfov = (camera.fov * Math.PI) / 180;
  const hfov = 2 * Math.atan(Math.tan(vfov / 2) * camera.aspect);
  const fov = Math.min(vfov, hfov);
  return (margin * radius) / Math.sin(fov / 2);
}

/** Put the camera looking at the box from a view's direction, the box filling the view. */
export function frameBox(
  camera: PerspectiveCamera,
  target: Vector3,
  box: Box3,
  view: ViewName | 'three-quarter' = 'three-quarter',
): void {
  box.getCenter(_centre);
  target.copy(_centre);
  const [x, y, z] = VIEW_DIRECTIONS[view];
  _dir.set(x, y, z).normalize();
  camera.position.copy(_centre).addScaledVector(_dir, fitDistance(camera, box));
  camera.lookAt(target);
}

/**
 * Follow: move target and camera together towards the box's centre (horizontally, and
 * vertically only by what the figure's centre moves), smoothed by `rate` per second.
 */
export function followBox(
  camera: PerspectiveCamera,
  target: Vector3,
  box: Box3,
  dtS: number,
  rate = 6,
): void {
  box.getCenter(_centre);
  const k = 1 - Math.exp(-rate * Math.max(dtS, 0));
  _step.subVectors(_centre, target).multiplyScalar(k);
  target.add(_step);
  camera.position.add(_step);
}
