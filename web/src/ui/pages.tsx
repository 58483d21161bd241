/**
 * The app's pages, in nav order. Adding a page is one line here: its path, its nav label (or
 * null to keep it out of the nav, e.g. a page reached by a link) and its element.
 */
import type { ReactElement } from 'react';
import { DemoPage } from './DemoPage';
import { HomePage } from './HomePage';
import { SessionPage } from './SessionPage';

export interface Page {
  path: string;
  label: string | null;
  element: ReactElement;
}

export const PAGES: readonly Page[] = [
  { path: '/', label: 'Home', element: <HomePage /> },
  { path: '/demo', label: 'Demo', element: <DemoPage /> },
  { path: '/s/:token', label: null, element: <SessionPage /> },
];
