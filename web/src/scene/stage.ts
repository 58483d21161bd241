/**
 * What every 3D view has besides its figure: the background, the floor grid and the lights,
 * built the same way on the main thread (Viewport) and in the render worker (render.worker.ts),
 * so the two scenes match object for object (SceneMirror). Nothing here touches the DOM.
 */
import {
  AmbientLight,
  Color,
  DirectionalLight,
  GridHelper,
  HemisphereLight,
  type Scene,
} from 'three';

/** The floor grid, background and lights, added to `scene`; the grid is returned. */
export function buildStage(scene: Scene): GridHelper {
  scene.background = new Color(0x20252e);
  const grid = new GridHelper(4, 16, 0x66738a, 0x3a4250);
  grid.rotation.x = Math.PI / 2; // GridHelper lies in xz; the floor is xy
  scene.add(grid);
  const sky = new HemisphereLight(0xdfe8ff, 0x3a3228, 1.1);
  sky.position.set(0, 0, 1);
  scene.add(sky);
  scene.add(new AmbientLight(0xffffff, 0.25));
  const sun = new DirectionalLight(0xffffff, 1.9);
  sun.position.set(2.5, -2, 4);
  scene.add(sun);
  const rim = new DirectionalLight(0x9fb4ff, 0.6);
  rim.position.set(-3, 2.5, 2);
  scene.add(rim);
  // the floor, grid and lights never move: no matrix recomposed for them per frame
  for (const o of scene.children) {
    o.updateMatrix();
    o.matrixAutoUpdate = false;
  }
  return grid;
}

/** The WebGL renderer's name on a context from `canvas`, or '' (asked of a throwaway context). */
export function rendererName(canvas: HTMLCanvasElement | OffscreenCanvas): string {
  try {
    const gl = canvas.getContext('webgl2') as WebGL2RenderingContext | null;
    if (!gl) return '';
    const info = gl.getExtension('WEBGL_debug_renderer_info');
    const name = String(gl.getParameter(info ? info.UNMASKED_RENDERER_WEBGL : gl.RENDERER) ?? '');
    gl.getExtension('WEBGL_lose_context')?.loseContext();
    return name;
  } catch {
    return '';
  }
}

/** Whether a renderer's name is a software rasteriser's (SwiftShader, llvmpipe). */
export function isSoftware(name: string): boolean {
  return /swiftshader|llvmpipe|softpipe|software/i.test(name);
}
